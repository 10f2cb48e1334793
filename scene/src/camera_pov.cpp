// Cam<N>.pov: one camera with its lights; includes Globals.inc (report Sec. 3).
#include <string>

#include "povstream/scene/scene_writer.hpp"

namespace povstream::scene {

std::string camera_pov(const config::PovrayConfig& cfg, const config::Camera& cam) {
  const std::string id = std::to_string(cam.id);
  std::string t;
  t += "// Cam" + id + ".pov: camera " + id +
       " of povstream's output, with its lights. Render e.g. frame 12:\n";
  t += "//   povray +ICam" + id + ".pov +Opng/Cam" + id + "_12.png Declare=timestep=12 +W800 +H600\n";
  t += "// Positions are lattice points of waLBerla <x,y,z>, written as POV-Ray <x,z,y>.\n";
  t += "#version 3.7;\n";
  t += "global_settings{ assumed_gamma 1.0 }\n";
  t += "#include \"Globals.inc\"\n\n";

  // The point looked at, declared for the camera and for the overlay (camera_overlay).
  if (cam.follow) {
    // Follows the object: dat/Objects_<frame>.inc (included by Globals.inc) declares its position from
    // the first frame that knows it on; before that the camera looks at the domain's centre.
    const std::string name = "object" + std::to_string(*cam.follow) + "_position";
    t += "#ifdef (" + name + ")\n";
    t += "   #declare povstream_camera_look_at = " + name + ";\n";
    t += "#else\n";
    t += "   #declare povstream_camera_look_at = " + pov_vector(cam.look_at) + ";\n";
    t += "#end\n";
  } else {
    t += "#declare povstream_camera_look_at = " + pov_vector(cam.look_at) + ";\n";
  }
  // look_at last: POV-Ray orients the camera from the sky and right vectors given before it.
  t += "camera{\n";
  t += "   location " + pov_vector(cam.position) + "\n";
  t += "   right x*image_width/image_height\n";
  if (cam.sky) t += "   sky " + pov_vector(*cam.sky) + "\n";
  if (cam.angle) t += "   angle " + pov_number(*cam.angle) + "\n";
  t += "   look_at povstream_camera_look_at\n";
  t += "}\n";

  // Soft shadows at render time (povstream render --area-lights N declares povstream_area_lights): each
  // point light becomes a disc of N x N samples facing the point it lights (orient), its diameter a tenth
  // of its distance to the camera's look-at point, so it is about 6 degrees wide seen from the scene
  // whatever the domain's size. A shadow's soft edge is then a tenth of the distance from the object that
  // casts it to the surface it falls on: contact shadows stay sharp and keep their shape, a shadow thrown
  // across the domain gets an edge that reads as light, not as geometry. Lights the povray block gives as
  // area lights keep their own rectangle.
  if (!cam.point_lights.empty())
    t += "#ifndef (povstream_area_lights)\n   #declare povstream_area_lights = 0;\n#end\n";
  for (const auto& l : cam.point_lights) {
    const std::string pos = pov_vector(l.position);
    t += "light_source{ " + pos + " color rgb " + pov_color(l.color) + "\n";
    t += "#if (povstream_area_lights > 0)\n";
    const std::string size = "0.1 * vlength(" + pos + " - povstream_camera_look_at)";
    t += "   area_light x * " + size + ", z * " + size +
         ", povstream_area_lights, povstream_area_lights adaptive 1 jitter circular orient\n";
    t += "#end\n";
    t += "}\n";
  }
  for (const auto& l : cam.area_lights) {
    // lowerleft and topright are the rectangle's two axes: directions, swapped like points.
    t += "light_source{ " + pov_vector(l.position) + " color rgb " + pov_color(l.color) + "\n";
    t += "   area_light " + pov_vector(l.lowerleft) + ", " + pov_vector(l.topright) + ", " +
         std::to_string(l.sample_x) + ", " + std::to_string(l.sample_y) + "\n";
    if (l.fade_distance) t += "   fade_distance " + pov_number(*l.fade_distance) + "\n";
    if (l.fade_power) t += "   fade_power " + pov_number(*l.fade_power) + "\n";
    t += "}\n";
  }
  t += camera_overlay(cfg, cam);
  return t;
}

}  // namespace povstream::scene
