-- docs/troubleshooting.md: a loop whose condition never turns false (count is never raised),
-- stopped by SIGTERM at the line it is on.
local count, wanted = 0, 10
while count < wanted do local next = count + 1 end
