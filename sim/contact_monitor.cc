#include "contact_monitor.h"

#include "mjcf_builder.h"

namespace ikinqp::sim {

ContactMonitor::ContactMonitor(const mjModel& m, const std::vector<std::string>& arms)
    : label_(m.ngeom), arm_geom_(m.ngeom, false) {
  for (int g = 0; g < m.ngeom; ++g) {
    const int body = m.geom_bodyid[g];
    const char* geom_name = mj_id2name(&m, mjOBJ_GEOM, g);
    if (body == 0) {
      label_[g] = geom_name != nullptr ? geom_name : "world/geom" + std::to_string(g);
      continue;
    }
    const std::string body_name = mj_id2name(&m, mjOBJ_BODY, body);
    // A set primitive keeps its geom's name, the daemon's name of it: "obstacle_set/<s>#<e>".
    if (body_name.rfind(kObstacleSetPrefix, 0) == 0 && geom_name != nullptr) label_[g] = geom_name;
    for (const std::string& arm : arms) {
      if (body_name.rfind(arm + "/", 0) == 0) {
        label_[g] = body_name;  // "<arm>/<link>": several geoms of a link share it
        arm_geom_[g] = true;
      }
    }
  }
}

std::string ContactMonitor::label(int geom, const ObstaclePool& obstacles) const {
  const int id = obstacles.obstacle_id(geom);
  if (id >= 0) return "obstacle/" + std::to_string(id);
  return label_[geom];
}

void ContactMonitor::scan(const mjData& d, const ObstaclePool& obstacles,
                          std::vector<Contact>& out) const {
  out.clear();
  for (int i = 0; i < d.ncon; ++i) {
    const mjContact& c = d.contact[i];
    if (c.dist > 0.0) continue;  // inside the margin only
    int a = c.geom1, b = c.geom2;
    if (!arm_geom_[a]) std::swap(a, b);
    if (!arm_geom_[a]) continue;
    Contact k;
    k.geom_a = label(a, obstacles);
    k.geom_b = label(b, obstacles);
    k.distance = c.dist;
    for (int j = 0; j < 3; ++j) k.position[j] = c.pos[j];
    out.push_back(std::move(k));
  }
}

}  // namespace ikinqp::sim
