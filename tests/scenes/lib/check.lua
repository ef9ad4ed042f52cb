-- The reference-library test scenes' check against a closed form: prints one `check` line, and is
-- an error (the scene exits 1) when the relative difference is beyond the tolerance.
return function(name, got, want, tolerance)
  local difference = math.abs(got - want) / math.max(math.abs(want), 1e-300)
  print(("check %s: %.12g, want %.12g, relative difference %.3g"):format(name, got, want, difference))
  if not (difference <= tolerance) then
    error(("%s: got %.12g, want %.12g (relative difference %.3g > %.3g)"):format(name, got, want, difference, tolerance))
  end
end
