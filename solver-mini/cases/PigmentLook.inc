// A pigment colour map for a DensField's box (the sphere demo's velocity plane): the box's surface is
// coloured by the field with the perceptually uniform viridis map (dark violet at the range's low end,
// yellow at its high end; readable in grey print), its colours given in sRGB as the map is published.
// The finish emits the pigment's colour and takes no light, so one colour means one value everywhere in
// the picture, and the legend (which applies this look to a ramp) shows the same colours.
#declare ViridisColorMap = color_map {
   [0.00 srgb <0.267, 0.005, 0.329>]
   [0.25 srgb <0.229, 0.322, 0.546>]
   [0.50 srgb <0.128, 0.567, 0.551>]
   [0.75 srgb <0.369, 0.789, 0.383>]
   [1.00 srgb <0.993, 0.906, 0.144>]
}

#macro ViridisPigment(dens)
texture {
   pigment { function { dens(x,y,z) } color_map { ViridisColorMap } }
   finish { emission 1 diffuse 0 ambient 0 }
}
#end
