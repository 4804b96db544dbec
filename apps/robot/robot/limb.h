// One device on the robot's state vector: an arm or a hand. Drivers (drivers/) and the
// simulated limbs (robot/sim_limb.cpp) implement it; the app talks to limbs only through
// robot/robot.h.
//
// Units at this boundary (each driver converts to its own wire units):
//   arm joints  radians
//   hand DOF    normalized, 0 = open ... 1 = closed
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "core/clock.h"
#include "core/params.h"
#include "core/registry.h"
#include "omni/error.h"

namespace omni::robot {

// The link to a device failed: refused, lost, timed out, or the device sent bytes that do
// not parse. The app holds and may reconnect; the message says which device and what.
class LinkError : public omni::Error {
 public:
  using omni::Error::Error;
};

// What a limb is: the app picks per-DOF rules by it (the recorder's motion units, the
// scripted teleoperator), never by driver names.
enum class LimbPart { kArm, kHand };
struct LimbKind {
  LimbPart part = LimbPart::kArm;
  bool simulated = false;  // a model on the loop clock, not a device
};

class Limb {
 public:
  virtual ~Limb() = default;
  virtual std::string_view name() const = 0;  // "right_arm"
  virtual std::size_t dof() const = 0;
  virtual LimbKind kind() const = 0;
  // Opens the link (or reopens it after a LinkError). Throws LinkError.
  virtual void connect() = 0;
  // The latest measured positions, `dof()` values in app units. Throws LinkError.
  virtual void read(std::span<double> q) = 0;
  // Streams one position target (app units) that the app has already limited and checked.
  // Throws LinkError.
  virtual void command(std::span<const double> q) = 0;
  // Stop moving and keep the current position (the app's safe hold). Best effort: must not
  // throw, a dead link simply stays dead.
  virtual void hold() noexcept = 0;
  virtual void close() noexcept = 0;
};

struct LimbContext {
  const Clock* clock = nullptr;  // the loop's clock (simulated limbs integrate on it)
  std::string config_dir;
  Nanos command_period = 0;      // how often command() comes (0: not known)
};

// Builds a limb from its robot.limbs[i] mapping (its "driver" key picked the factory; the
// factory reads "name" and its own keys).
using LimbFactory = std::function<std::unique_ptr<Limb>(const Params& params, const LimbContext& context)>;
using LimbRegistry = Registry<LimbFactory>;

}  // namespace omni::robot
