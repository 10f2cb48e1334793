// The breaking dam's tank (dam.prm), appended to Globals.inc: a tiled floor and two back walls around the
// 64 x 32 x 48 cell domain, so the water has something to refract and to cast caustics on. POV-Ray's
// <x, z, y>: y is the solver's z (up). The water's mesh closes on the domain's faces (outside is gas), so
// the tank stands a little off them: coincident faces would speckle.
#declare DamTile = texture {
   pigment { checker color rgb <0.85, 0.85, 0.8> color rgb <0.25, 0.3, 0.45> scale 4 }
   finish { ambient 0.15 diffuse 0.75 }
}
box { <-1.05, -1, -1.05>, <65.05, -0.05, 33.05> texture { DamTile } }   // floor, below solver z = 0
box { <-1.05, -1, -1.05>, <-0.05, 48, 33.05> texture { DamTile } }      // wall behind solver x = 0
box { <-1.05, -1, 32.05>, <65.05, 48, 33.05> texture { DamTile } }      // wall behind solver y = 32
