#pragma once
// ft-train's option binding: every FaceModelTrainingOptions field bound once to its option, by
// the part of the model it trains (main.cpp binds the data, the output and the reuse of models).

#include <CLI/CLI.hpp>
#include <string>

#include "facetrack/track/face_model_training.hpp"

namespace facetrack::apps {

// Binds an option once to its field (its default shown); no(): a --no-X flag that clears a field.
struct Bind {
  CLI::App& app;
  template <typename T>
  CLI::Option* operator()(const std::string& name, T& field, const std::string& help) const {
    return app.add_option(name, field, help)->capture_default_str();
  }
  void no(const std::string& name, bool& field, const std::string& help) const {
    app.add_flag_callback(
        name, [&field] { field = false; }, help);
  }
};

// The shape and texture models, the patch experts and the profile views.
void bind_model_options(const Bind& bind, FaceModelTrainingOptions& o);
// The texture regressor, the start regressor and the landmark refiner.
void bind_regressor_options(const Bind& bind, FaceModelTrainingOptions& o);

}  // namespace facetrack::apps
