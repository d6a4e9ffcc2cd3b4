// Controllers by name (controller.h).
#include "sh/control/controller.h"
#include "sh/control/policy.h"
#include "sh/control/tsid.h"
#include "sh/control/wbc.h"

namespace sh::control {

std::unique_ptr<Controller> make_controller(const std::string& spec, const robot::RobotModel& model,
                                            const JointGains& gains, int* window_step) {
  if (window_step) *window_step = 1;
  if (spec == "tsid") return std::make_unique<TsidController>(model, gains);
  if (spec == "baseline") return std::make_unique<WholeBodyController>(model, gains);
  if (spec.rfind("onnx:", 0) == 0) {
    const std::string folder = spec.substr(5);
    if (folder.empty())
      throw std::invalid_argument("onnx: needs SONIC's policy folder (model_encoder.onnx, model_decoder.onnx), e.g. onnx:GEAR-SONIC");
    if (window_step) *window_step = kPolicyWindowStep;
    return std::make_unique<SonicPolicy>(folder, model, gains);
  }
  throw std::invalid_argument("unknown controller '" + spec + "' (tsid, baseline or onnx:FOLDER)");
}

}  // namespace sh::control
