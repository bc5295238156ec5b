#include "retarget_options.hpp"

#include "cli_options.hpp"

namespace facetrack::apps {

void add_retarget_options(CLI::App& app, SequenceRetargetOptions& options, const std::string& group,
                          const std::string& prefix, const std::string& prior_weight_names) {
  auto grouped = [&](CLI::Option* option) { return group.empty() ? option : option->group(group); };
  auto add = [&](const std::string& names, auto& field, const std::string& help) {
    return grouped(app.add_option(names, field, prefix + help)->capture_default_str());
  };
  RetargetOptions& solve = options.retarget;
  add("--neutral-frame", options.neutral_frame,
      "The frame of the user's neutral face (default -1: calibrated on the first --neutral-seconds, or live on "
      "--live-neutral-seconds)");
  add("--neutral-seconds", options.neutral.search_seconds,
      "Files: the neutral face is calibrated on the confident near-frontal frames of the first this many seconds, "
      "held back until then");
  add("--live-neutral-seconds", options.live_window_seconds,
      "Live calibration: the neutral face is refined over the first this many seconds after the first tracked "
      "frame (and after each recalibration)");
  add("--neutral-max-rotation", options.neutral.max_rotation_degrees,
      "Calibration frames are turned at most this far (yaw or pitch, degrees)");
  add("--neutral-fitted-candidates", options.neutral.fitted_candidates,
      "Files: the first K0 is the best of this many candidate frames fitted with the 3D identity model (the "
      "candidates are ranked first by the mean face's fit)");
  grouped(app.add_flag("!--no-rest-levels", options.calibration.rest_levels,
                       prefix + "Calibration: do not move the neutral face to each shape's rest level"));
  grouped(app.add_flag("!--no-turn-trends", options.calibration.turn_trends,
                       prefix + "Calibration: take the coefficients as fitted, not less what follows the head's turn "
                                "(which is K0's depth error; docs/retargeting.md)"));
  add("--rest-quantile", options.calibration.rest_quantile,
      "Calibration: the quantile of a shape's coefficients over the least expressive frames taken as its rest level");
  add("--calibration-rounds", options.calibration.rounds,
      "Rounds of the neutral calibration (0: the best single frame, as the paper)");
  add("--calibration-frames", options.calibration.max_frames,
      "Calibration: at most this many candidate frames, evenly spread over the window");
  add("--calibration-alternations", options.calibration.fit_alternations,
      "Calibration: pose/coefficient alternations of each frame's fit in a round (it starts from the last round's)");
  add("--calibration-joint-iterations", options.calibration.fit_joint_iterations,
      "Calibration: joint pose and coefficient iterations of each frame's fit in a round");
  grouped(app.add_flag_function(
      "--live-calibration", [&options](std::int64_t) { options.mode = CalibrationMode::Live; },
      prefix + "Coefficients from the first tracked frame, the neutral face refined while the calibration window "
               "lasts (the default for ft-track --camera, --vmc and --realtime); default for files: hold the window "
               "back and calibrate first"));
  grouped(app.add_option_function<std::string>(
                  "--expression-transfer",
                  [&options](const std::string& given) {
                    options.key_shapes.expressions = parse_enum<ExpressionTransfer>(given);
                    options.choose_expression_transfer = false;
                  },
                  prefix + "How the avatar's blendshapes become the user's key shapes: its own displacements, or "
                           "deformation transfer onto the user's neutral face (the paper's); default: chosen for the "
                           "avatar, displacements for a face of the 3D landmark model's family (the ICT avatar)")
              ->check(&detail::refuse_unknown_word<ExpressionTransfer>, "")
              ->type_name("TEXT:{" + enum_word_list<ExpressionTransfer>(",") + "}"));
  add("--smoothing-radius", options.smoothing.radius,
      "Files: the landmarks may be averaged over this many frames on each side before the solve (Gaussian "
      "weights, as wide as their measured noise needs; 0: none); each frame waits for as many later ones");
  add("--smoothing-target-noise", options.smoothing.target_noise,
      "The white landmark noise the smoothing leaves (pixels of a face 100 px between the eyes)");
  add("--live-smoothing-radius", options.live_smoothing_radius,
      "Live calibration: the same look-ahead, frames (each adds a frame's time to the latency)");
  add(prior_weight_names, solve.prior_weight,
      "W1 of eq. 21: the weight of the animation prior -ln N(b, b_-1, b_-2)");
  add("--coefficient-weight", solve.coefficient_weight, "The ridge |b|^2 on the blendshape coefficients");
  add("--sparsity-weight", solve.sparsity_weight,
      "The sparsity term sum_j b_j: shapes the landmarks do not need stay at 0");
  add("--antagonist-weight", solve.antagonist_weight,
      "The products of opposite shapes (eyeWide and eyeSquint, mouthSmile and mouthFrown, ...)");
  add("--reference-noise", solve.reference_noise,
      "The landmark noise (pixels of a face 100 px between the eyes) at which the weights apply as given");
  grouped(app.add_flag("!--fixed-noise", solve.adapt_to_noise,
                       prefix + "Do not scale the prior terms by the landmark noise measured on the sequence"));
  add("--jaw-weight", solve.weights.jaw, "Weight of the jaw landmarks 0-16 (squared residuals)");
  add("--brow-weight", solve.weights.brows, "Weight of the brow landmarks 17-26 (squared residuals)");
  add("--lip-weight", solve.weights.lips, "Weight of the lip landmarks 48-67 (squared residuals)");
  add("--alternations", solve.alternations, "Pose/coefficient alternations per frame");
  add("--pose-iterations", solve.pose_iterations, "Levenberg-Marquardt iterations of each alternation's pose step");
  add("--joint-iterations", solve.joint_iterations,
      "Joint pose+coefficient Levenberg-Marquardt iterations per frame after the alternation (0: none)");
  add("--exclude-shapes", solve.excluded_prefixes,
      "Blendshapes whose names start with these are left out of the solve and written as 0 (the animation prior "
      "must leave out the same ones: ft-train-prior --exclude, or --no-prior)");
}

void add_animation_file_options(CLI::App& app, std::filesystem::path& gltf, std::string& gltf_head_node,
                                std::filesystem::path& livelink_csv) {
  app.add_option("--gltf", gltf,
                 "Write the avatar with the animation added (.glb: morph weights and the head's rotation); a glTF "
                 "--avatar is kept whole (materials, textures, nodes, skins, extensions)");
  app.add_option("--gltf-head-node", gltf_head_node,
                 "--gltf: the node the head rotation drives (default: the VRM head bone, a joint named Head, else the "
                 "mesh's node)");
  app.add_option("--livelink-csv", livelink_csv,
                 "Write the animation as the CSV of Epic's Live Link Face app (Unreal's LiveLinkFaceImporter, Blender "
                 "add-ons; docs/live.md): Timecode, BlendShapeCount, the 52 ARKit shapes, head and eye rotations");
}

}  // namespace facetrack::apps
