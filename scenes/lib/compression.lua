-- The compression tests of the paper, shared by unconfined_compression.lua and
-- confined_compression.lua: `setup.confined` keeps the rigid side wall in place.
-- The scenes' headers list the parameters (--set key=value) and what they print.
local timestep = require "lib.timestep"
local fidelity = require "lib.fidelity"
return function(setup)
  local p = firn.params { fidelity = "smoke", snow = "rounded", ratio = 0.2, rolling = 0.3, seed = 1,
                          dt = 0.0, fraction = 0.0, soften = 1.0, diameter = 1e-3, law = "hertz_mindlin",
                          unsafe = false, stiffness = 0.0, compression_breaks = false, relaxation = 0.0,
                          every = 0.0, speed = 0.0, strain = 0.0, sample_scale = 1.0,
                          density = 0.0 }

  local levels = {
    smoke = { radius = 0.004, height = 0.004, speed = 0.5, strain = 0.12, fraction = 0.5 },
    fast = { radius = 0.010, height = 0.005, speed = 0.1, strain = 0.15, fraction = 0.5 },
    paper = { radius = 0.020, height = 0.010, speed = 0.01, strain = 0.30, dt = 1e-7 },
  }
  local level = fidelity.choose(p, levels, { "speed", "strain" })
  if setup.confined then level.strain = math.max(level.strain, 0.22) end  -- past 20 %: its second result
  local densities = { rounded = 350, faceted = 400 }
  local density = densities[p.snow]
  if not density then error("snow must be rounded or faceted, got '" .. p.snow .. "'") end
  fidelity.positive(p, { "sample_scale" })
  if p.density < 0 then error("density must be >= 0 (0: the snow's), got " .. p.density) end
  if p.density > 0 then density = p.density end
  level.radius, level.height = level.radius * p.sample_scale, level.height * p.sample_scale

  -- Coarse grains (docs/model.md, "Coarse-grained snow"): a sample only a few grains high has the
  -- strength of a few bonds; docs/speed-accuracy.md ("The grain size") measures it.
  local grains_high = level.height / p.diameter
  if grains_high < 4 then
    print(("warning: the sample is %.3g grains high and %.3g across (fewer than 4): its strength depends on the "
           .. "grain size (docs/speed-accuracy.md, \"The grain size\")"):format(grains_high, 2 * level.radius / p.diameter))
  end

  -- The paper's Table 1.
  local ice = firn.material { name = "ice", density = 917, young = 9e9 / p.soften, poisson = 0.3, friction = 0.3,
                              restitution = 0.2, rolling_friction = p.rolling }
  local step = timestep(p, level)
  local sim = firn.simulation { timestep = step.timestep, timestep_fraction = step.timestep_fraction,
                                gravity = {0, 0, -9.81}, contact = p.law, unsafe_timestep = p.unsafe,
                                contact_options = { rolling = "epsd" }, expected_speed = level.speed }
  local snow = sim:pack { region = firn.cylinder { base = {0, 0, 0}, radius = level.radius, height = level.height },
                          diameter = p.diameter, density = density, material = ice, seed = p.seed }
  -- The paper's bonds (Table 1: Eb = 90 GPa, 2 MPa strengths: sim:bond's defaults).
  sim:bond { particles = snow, distance = 1.1, ratio = p.ratio, compression_breaks = p.compression_breaks,
             relaxation_time = p.relaxation,
             young = p.stiffness == 0 and 9e10 / p.soften or nil,
             stiffness = p.stiffness > 0 and p.stiffness / p.soften or nil }
  sim:plane { point = {0, 0, 0}, normal = {0, 0, 1}, material = ice, name = "floor" }
  if setup.confined then
    -- The rigid side wall of the sample holder, left in place.
    sim:cylinder { point = {0, 0, 0}, axis = {0, 0, 1}, radius = level.radius, inside = true, material = ice,
                   name = "side wall" }
  end
  local plate = sim:plane { point = {0, 0, level.height}, normal = {0, 0, -1}, material = ice,
                            velocity = {0, 0, -level.speed}, name = "plate" }

  local area = math.pi * level.radius ^ 2
  local function strain() return level.speed * sim:time() / level.height end
  local function stress() return plate:force()[3] / area end

  local duration = level.strain * level.height / level.speed
  local every = p.every > 0 and p.every or duration / 20
  sim:output { every = every }
  sim:record { every = duration / 400,
               columns = { "time", {"strain", strain}, {"stress_Pa", stress}, "bonds_intact", "bonds_broken" } }
  local strength = 0
  local stress_at = { 0, 0 }  -- mean stress over 9-11 % and 19-21 % strain
  local samples_at = { 0, 0 }
  sim:every { interval = duration / 2000, call = function()
    local e = strain()
    if e <= 0.10 then strength = math.max(strength, stress()) end
    for k, at in ipairs { 0.10, 0.20 } do
      if math.abs(e - at) <= 0.01 then
        stress_at[k], samples_at[k] = stress_at[k] + stress(), samples_at[k] + 1
      end
    end
  end }
  sim:run { time = duration }
  for k = 1, 2 do stress_at[k] = samples_at[k] > 0 and stress_at[k] / samples_at[k] or 0 / 0 end

  if setup.confined then
    firn.result("stress_at_10_percent", stress_at[1] / 1e3, "kPa", "no figure: Table 4 lists the run only")
    firn.result("stress_at_20_percent", stress_at[2] / 1e3, "kPa", "no figure")
    firn.result("compressive_strength", strength / 1e3, "kPa", "no figure (highest stress in the first 10 % strain)")
  else
    firn.result("compressive_strength", strength / 1e3, "kPa",
                "1 kPa (2 min sintering) to 10 kPa (1000 min), rounded snow, Fig. 5; model bond ratios 0.1-0.3")
  end
  firn.result("density", snow.density, "kg/m3", tostring(density))
end
