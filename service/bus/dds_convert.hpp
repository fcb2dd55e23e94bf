#pragma once
// The DDS converter (the one file that includes the idlc-generated C types): pipeline values <->
// ROS 2-compatible DDS samples. The bus transport itself comes with the daemon (issue 5).

#include <string>

#include "core/geometry/se3.hpp"
#include "ros_pose.h"

namespace splatmap::bus {

/// ROS builtin_interfaces/Time of a time in seconds (nanoseconds rounded, carried into sec).
builtin_interfaces_msg_dds__Time_ to_ros_time(double t_s);

/// geometry_msgs/PoseStamped of camera-to-map pose T_w_c at t_s in frame `frame_id`. The
/// sample's header.frame_id points into `frame_id`, which must outlive the sample.
geometry_msgs_msg_dds__PoseStamped_ to_ros_pose(double t_s, const SE3& T_w_c,
                                                const std::string& frame_id);

/// Camera-to-map pose of a PoseStamped sample.
SE3 from_ros_pose(const geometry_msgs_msg_dds__PoseStamped_& msg);

}  // namespace splatmap::bus
