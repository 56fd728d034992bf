eye 0 0 10

surface matte no_such_colour
