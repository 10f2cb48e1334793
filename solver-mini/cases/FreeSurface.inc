// Listing 11 of the report: POV-Ray material for the free surface (texture FreeSurface, interior WaterInt,
// used by the PovVisType of dam.prm), and the photon map the refracting, reflecting water needs.
global_settings {
   photons {
      spacing 0.6           // lattice cells between photons; with Listing 11's dispersion (7 wavelengths)
                            // a frame of the demo still renders in well under a minute
      autostop 0
      jitter 0.4
   }
}

#declare FreeSurface = texture {
   pigment { rgbt <0, 0, 0, 1> }
   finish {
      ambient 0.05
      diffuse 0.25
      brilliance 6.0
      phong 0.8
      phong_size 120
      reflection { 0.01, 0.7 }
   }
}

#declare WaterInt = interior {
   ior 1.33
   dispersion 1.05
   media {
      absorption <0.05,0.05,0>
   }
}
