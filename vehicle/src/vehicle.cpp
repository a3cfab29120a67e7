#include "skein/vehicle/vehicle.hpp"

#include "skein/control/attitude.hpp"

namespace skein {

Vehicle::Vehicle(const Scenario& sc, int id, std::shared_ptr<const FormationController> controller,
                 std::shared_ptr<const plant::TurbulenceField> field, const Eigen::Vector3d* start_W)
    : controller_(controller ? std::move(controller) : std::make_shared<const FormationController>(sc)),
      airframe_(sc, id, std::move(field), start_W),
      estimator_(sc),
      state_(ControllerState::initial(sc, id)),
      ws_(*controller_),
      compact_states_(sc.compact_states) {
  out_.state.vehicle_id = id;
  out_.state.role = state_.role;
  out_.command.attitude.yaw_rad = state_.yaw_hold_rad;
}

const VehicleStateMsg& Vehicle::control(std::int64_t k, const Inbox& inbox) {
  k_ = k;
  plant::Measurement m;
  if (airframe_.has_sensors()) m = airframe_.measure(k);
  estimator_.update(&m, airframe_.truth(), out_.command, &estimator_state_, &estimate_);
  controller_->step(k, estimate_, inbox, &state_, &ws_, &out_);
  out_.state.truth_p_W = airframe_.truth().p_W;
  out_.state.truth_v_W = airframe_.truth().v_W;
  if (compact_states_) {
    round_to_single(&out_.state);
    out_.state.thrust_tilt = thrust_tilt(out_.state.euler_rad);
  }
  return out_.state;
}

}  // namespace skein
