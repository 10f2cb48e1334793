// The breaking dam's tank (dam.prm), appended to Globals.inc: a tiled floor and two back walls around the
// 64 x 32 x 48 cell domain, so the water has something to refract and to cast caustics on. POV-Ray's
// <x, z, y>: y is the solver's z (up).
#declare DamTile = texture {
   pigment { checker color rgb <0.85, 0.85, 0.8> color rgb <0.25, 0.3, 0.45> scale 4 }
   finish { ambient 0.15 diffuse 0.75 }
}
box { <0, -1, 0>, <64, 0, 32> texture { DamTile } }                        // floor (solver z = 0)
box { <-1, -1, 0>, <0, 48, 32> texture { DamTile } }                       // wall at solver x = 0
box { <-1, -1, 32>, <64, 48, 33> texture { DamTile } }                     // wall at solver y = 32
