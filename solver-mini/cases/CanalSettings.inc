// Scene settings of the canal demo, included at the top of Globals.inc (before the DensFields):
// trilinear interpolation of the density field, so Listing 9's isosurface is smooth (the report used 2).
#declare densfield1_interpolation = 1;
