-- firn.params without a simulation: the values come back as results.
local p = firn.params { count = 3, scale = 1.5, label = "abc", flag = false }
local q = firn.params { other = 2 }
firn.result("count", p.count, "-")
firn.result("count_is_integer", math.type(p.count) == "integer" and 1 or 0, "-")
firn.result("scale", p.scale, "-")
firn.result("label_length", #p.label, "-")
firn.result("flag", p.flag and 1 or 0, "-")
firn.result("other", q.other, "-")
