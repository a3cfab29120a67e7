#include "skein/agent/vehicle.hpp"

namespace skein::agent {

Vehicle::Vehicle(const Scenario& sc, int id, std::shared_ptr<const FormationController> controller)
    : controller_(controller ? std::move(controller) : std::make_shared<const FormationController>(sc)),
      airframe_(sc, id),
      state_(ControllerState::initial(sc, id)),
      ws_(*controller_) {
  out_.state.vehicle_id = id;
  out_.state.role = state_.role;
  out_.command.attitude.yaw_rad = state_.yaw_hold_rad;
}

const VehicleStateMsg& Vehicle::control(std::int64_t k, const Inbox& inbox) {
  k_ = k;
  const plant::QuadrotorState x = airframe_.measure();
  controller_->step(k, x, inbox, &state_, &ws_, &out_);
  return out_.state;
}

}  // namespace skein::agent
