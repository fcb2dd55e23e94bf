#include "service/bus/dds_convert.hpp"

#include <cmath>
#include <cstdint>

namespace splatmap::bus {

builtin_interfaces_msg_dds__Time_ to_ros_time(double t_s) {
  const int64_t ns = static_cast<int64_t>(std::llround(t_s * 1e9));
  builtin_interfaces_msg_dds__Time_ out{};
  out.sec = static_cast<int32_t>(ns / 1000000000);
  out.nanosec = static_cast<uint32_t>(ns % 1000000000);
  return out;
}

geometry_msgs_msg_dds__PoseStamped_ to_ros_pose(double t_s, const SE3& T_w_c,
                                                const std::string& frame_id) {
  geometry_msgs_msg_dds__PoseStamped_ msg{};
  msg.header.stamp = to_ros_time(t_s);
  msg.header.frame_id = const_cast<char*>(frame_id.c_str());  // C type; never written through
  const Eigen::Vector3d& t = T_w_c.translation();
  const Eigen::Quaterniond& q = T_w_c.rotation();
  msg.pose.position = {t.x(), t.y(), t.z()};
  msg.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
  return msg;
}

SE3 from_ros_pose(const geometry_msgs_msg_dds__PoseStamped_& msg) {
  const auto& o = msg.pose.orientation;
  const auto& p = msg.pose.position;
  return SE3(Eigen::Quaterniond(o.w, o.x, o.y, o.z).normalized(), Eigen::Vector3d(p.x, p.y, p.z));
}

}  // namespace splatmap::bus
