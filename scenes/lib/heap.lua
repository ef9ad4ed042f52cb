-- The heap's angle, measured as the paper did (Theile et al., "Angle of repose"): the spheres on
-- the pedestal (axis distance < its radius, centre above its top, z = 0) sorted by azimuth into 6
-- sectors of 60 deg and by axis distance into bins a diameter wide; the surface in a bin is the top
-- of its highest sphere (a bin without spheres: the bare pedestal at the bin's centre); per sector a
-- straight line fitted to surface height against axis distance between fit_from and fit_to x the
-- pedestal radius; angle = atan(-slope). Used by angle_of_repose.lua and heap_measure.lua.
local heap = {}

--- options: pedestal_radius, pedestal_height (m), radius (the spheres', m), fit_from, fit_to (-),
--- verbose (print each sector's profile and a warning when no heap formed).
--- Returns { mean, spread (deg; NaN when no sector could be fitted), on_pedestal, height (m) }.
function heap.measure(sim, options)
  local pedestal_radius, radius = options.pedestal_radius, options.radius
  local sectors, bin = 6, 2 * radius
  local nbins = math.floor(pedestal_radius / bin + 0.999)
  local top = {}  -- top[sector][bin] = {r, surface height}
  for k = 1, sectors do top[k] = {} end
  local on_pedestal, height = 0, 0
  -- One bulk query for the spheres near the pedestal (over MPI ranks one exchange, not one a
  -- sphere), in the order of creation; the exact test below.
  local near = sim:particles_in { region = firn.cylinder { base = { 0, 0, -2 * radius }, radius = pedestal_radius + 2 * radius,
                                                           height = 1e3 } }
  for n = 1, near.count do
    local x, y, z = near.x[n], near.y[n], near.z[n]
    local r = math.sqrt(x * x + y * y)
    if r < pedestal_radius and z > 0 then
      on_pedestal = on_pedestal + 1
      local surface = z + near.radius[n]
      height = math.max(height, surface)
      local k = math.min(sectors, math.floor((math.atan(y, x) + math.pi) / (2 * math.pi) * sectors) + 1)
      local b = math.min(nbins, math.floor(r / bin) + 1)
      if not top[k][b] or surface > top[k][b][2] then top[k][b] = { r, surface } end
    end
  end

  local angles = {}
  for k = 1, sectors do
    local sx, sy, sxx, sxy, m = 0, 0, 0, 0, 0
    local profile = {}
    for b = 1, nbins do
      local t = top[k][b] or { (b - 0.5) * bin, 0 }  -- no sphere: the bare pedestal top
      profile[#profile + 1] = string.format("%.1f", t[2] * 1e3)
      if t[1] >= options.fit_from * pedestal_radius and t[1] <= options.fit_to * pedestal_radius then
        sx, sy, sxx, sxy, m = sx + t[1], sy + t[2], sxx + t[1] ^ 2, sxy + t[1] * t[2], m + 1
      end
    end
    local angle = 0 / 0
    if m >= 3 and m * sxx - sx * sx > 0 then
      local slope = (m * sxy - sx * sy) / (m * sxx - sx * sx)
      angle = math.deg(math.atan(-slope))
      angles[#angles + 1] = angle
    end
    if options.verbose then
      print(string.format("angle_of_repose: sector %d (azimuth %d to %d deg): %.1f deg from %d bins; surface (mm) "
                          .. "by bin of a diameter from the axis: %s", k, (k - 1) * 60 - 180, k * 60 - 180, angle, m,
                          table.concat(profile, " ")))
    end
  end

  local mean, spread = 0 / 0, 0 / 0
  if #angles > 0 then
    mean = 0
    for _, a in ipairs(angles) do mean = mean + a end
    mean = mean / #angles
    if #angles > 1 then
      spread = 0
      for _, a in ipairs(angles) do spread = spread + (a - mean) ^ 2 end
      spread = math.sqrt(spread / (#angles - 1))
    end
  end
  if options.verbose and height < 6 * radius then
    print(string.format("angle_of_repose: warning: no heap formed (%d spheres on the pedestal, the highest top %.1f mm "
                        .. "above it, less than 3 layers): the angle below means nothing", on_pedestal, height * 1e3))
  end
  return { mean = mean, spread = spread, on_pedestal = on_pedestal, height = height }
end

return heap
