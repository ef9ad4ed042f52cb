-- What a restricted scene may not do (firn check; firn run --sandbox). p.case:
--   "execute": os.execute; "popen": io.popen; "loadlib": package.loadlib; "debug": debug.sethook;
--   "outside": io.open of a file outside the scene's and the output folder (refused by --sandbox);
--   "write_outside": the same for writing (refused by firn check too); "binary": load of a
--   binary chunk; "inside": reads this very file and keeps the clocks (allowed)
local p = firn.params { case = "inside" }
if p.case == "execute" then os.execute("echo pwned") end
if p.case == "popen" then io.popen("echo pwned") end
if p.case == "loadlib" then package.loadlib("libc.so.6", "system") end
if p.case == "debug" then debug.sethook(print, "l") end
if p.case == "outside" then io.open("/etc/passwd") end
if p.case == "write_outside" then io.open("/tmp/firn_sandbox_test_written.txt", "w") end
if p.case == "binary" then
  local ok, message = load(string.dump(function() return 1 end))
  error("load of a binary chunk: " .. tostring(message))
end
local f = assert(io.open(debug.getinfo(1, "S").source:sub(2)))
f:close()
firn.result("clock_ok", (os.clock() >= 0 and os.time() > 0) and 1 or 0, "-")
