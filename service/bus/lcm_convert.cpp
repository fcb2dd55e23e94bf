#include "service/bus/lcm_convert.hpp"

#include <cmath>

namespace splatmap::bus {

int64_t to_utime(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

splatmap_lcm::pose_t to_lcm_pose(double t_s, const SE3& T_w_c) {
  splatmap_lcm::pose_t msg{};
  msg.utime = to_utime(t_s);
  const Eigen::Vector3d& t = T_w_c.translation();
  const Eigen::Quaterniond& q = T_w_c.rotation();
  for (int i = 0; i < 3; ++i) {
    msg.pos[i] = t[i];
    msg.vel[i] = 0.0;
    msg.rotation_rate[i] = 0.0;
    msg.accel[i] = 0.0;
  }
  msg.orientation[0] = q.w();
  msg.orientation[1] = q.x();
  msg.orientation[2] = q.y();
  msg.orientation[3] = q.z();
  return msg;
}

SE3 from_lcm_pose(const splatmap_lcm::pose_t& msg) {
  const Eigen::Quaterniond q(msg.orientation[0], msg.orientation[1], msg.orientation[2],
                             msg.orientation[3]);
  return SE3(q.normalized(), Eigen::Vector3d(msg.pos[0], msg.pos[1], msg.pos[2]));
}

}  // namespace splatmap::bus
