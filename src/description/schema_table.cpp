// The schema's table (schema.hpp): every key of an experiment file, once. To add a key, see
// schema.hpp.
#include <utility>

#include "description/schema.hpp"

namespace needlebench::description {
namespace {

// The table's rows for the section `S` of ConditionSettings: each builder adds a key whose
// accessors read and write the field `field` of that section.
template <class S>
class SectionKeys {
 public:
  explicit SectionKeys(S ConditionSettings::*section) : section_(section) {}

  KeySpec& number(std::string key, double S::*field, std::string unit, Range range,
                  std::string doc) {
    KeySpec& k = add(std::move(key), KeyType::kNumber, std::move(unit), std::move(doc));
    k.range = range;
    auto section = section_;
    k.get = [section, field](const ConditionSettings& c) -> SchemaValue {
      return (c.*section).*field;
    };
    k.set = [section, field](ConditionSettings& c, const SchemaValue& v) {
      (c.*section).*field = std::get<double>(v);
    };
    return k;
  }

  KeySpec& integer(std::string key, int S::*field, long long lo, long long hi, std::string doc) {
    KeySpec& k = add(std::move(key), KeyType::kInteger, "", std::move(doc));
    k.int_lo = lo;
    k.int_hi = hi;
    auto section = section_;
    k.get = [section, field](const ConditionSettings& c) -> SchemaValue {
      return static_cast<long long>((c.*section).*field);
    };
    k.set = [section, field](ConditionSettings& c, const SchemaValue& v) {
      (c.*section).*field = static_cast<int>(std::get<long long>(v));
    };
    return k;
  }

  KeySpec& flag(std::string key, bool S::*field, std::string doc) {
    KeySpec& k = add(std::move(key), KeyType::kBool, "", std::move(doc));
    auto section = section_;
    k.get = [section, field](const ConditionSettings& c) -> SchemaValue {
      return (c.*section).*field;
    };
    k.set = [section, field](ConditionSettings& c, const SchemaValue& v) {
      (c.*section).*field = std::get<bool>(v);
    };
    return k;
  }

  // An enum field, written as one of the names of `values`.
  template <class E>
  KeySpec& choice(std::string key, E S::*field, std::vector<std::pair<std::string, E>> values,
                  std::string doc) {
    KeySpec& k = add(std::move(key), KeyType::kChoice, "", std::move(doc));
    for (const auto& [name, value] : values) k.choices.push_back(name);
    auto section = section_;
    k.get = [section, field, values](const ConditionSettings& c) -> SchemaValue {
      for (const auto& [name, value] : values) {
        if ((c.*section).*field == value) return name;
      }
      return std::monostate{};
    };
    k.set = [section, field, values](ConditionSettings& c, const SchemaValue& v) {
      for (const auto& [name, value] : values) {
        if (name == std::get<std::string>(v)) (c.*section).*field = value;
      }
    };
    return k;
  }

  KeySpec& numbers(std::string key, std::vector<double> S::*field, std::string unit, Range range,
                   std::string doc) {
    KeySpec& k = add(std::move(key), KeyType::kNumberList, std::move(unit), std::move(doc));
    k.range = range;
    auto section = section_;
    k.get = [section, field](const ConditionSettings& c) -> SchemaValue {
      return (c.*section).*field;
    };
    k.set = [section, field](ConditionSettings& c, const SchemaValue& v) {
      (c.*section).*field = std::get<std::vector<double>>(v);
    };
    return k;
  }

  // A field of a type of its own: the caller gives the accessors.
  KeySpec& custom(std::string key, KeyType type, std::string unit, std::string doc) {
    return add(std::move(key), type, std::move(unit), std::move(doc));
  }

  std::vector<KeySpec> keys;

 private:
  KeySpec& add(std::string key, KeyType type, std::string unit, std::string doc) {
    KeySpec k;
    k.echo = key;
    k.key = std::move(key);
    k.type = type;
    k.unit = std::move(unit);
    k.doc = std::move(doc);
    keys.push_back(std::move(k));
    return keys.back();
  }

  S ConditionSettings::*section_;
};

// A section of the table: its keys, the discriminator among them ("" for none), and whether
// the executor registry adds keys (executor).
SectionSpec sectionOf(std::string name, std::string doc, std::vector<KeySpec> keys,
                      std::string discriminator = "", bool registry_keys = false) {
  SectionSpec s;
  s.name = std::move(name);
  s.doc = std::move(doc);
  s.discriminator = std::move(discriminator);
  s.registry_keys = registry_keys;
  s.keys = std::move(keys);
  return s;
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

SectionSpec needleSection() {
  SectionKeys<NeedleConfig> k(&ConditionSettings::needle);
  k.number("radius", &NeedleConfig::radius, "m", Range::closed(0.004, 0.03), "circle radius");
  k.number("arc_deg", &NeedleConfig::arc_rad, "deg", Range::closed(90, 300), "arc length")
      .scaled(kDeg)
      .echoAs("arc_rad");
  k.number("wire_diameter", &NeedleConfig::wire_diameter, "m", Range::closed(0.0002, 0.002), "");
  k.integer("segments", &NeedleConfig::segments, 4, 64,
            "rigid segments of the elastic chain (ball joints between them)");
  k.number("youngs_modulus_gpa", &NeedleConfig::youngs_modulus, "GPa", Range::positive(),
           "steel; each joint gets E·I/L in bending and torsion (`sim/physics.hpp`)")
      .scaled(1e9)
      .echoAs("youngs_modulus");
  return sectionOf("needle", "the needle's geometry and elasticity", k.keys);
}

SectionSpec graspSection() {
  using G = GraspConfig;
  SectionKeys<G> k(&ConditionSettings::grasp);
  k.number("squeeze", &G::squeeze, "N", Range::closed(0.1, 50),
           "jaw force on the wire at 4 mm from the jaw tip");
  k.number("friction", &G::friction, "", Range::closed(0.05, 2),
           "wire on the jaw insert (Coulomb)");
  k.number("min_normal_force", &G::min_normal_force, "N", Range::positive(),
           "on each blade, for a closure to hold the wire (else M)");
  k.number("close_command", &G::close_command, "rad", Range::closed(-0.7, 0),
           "jaw target while squeezing");
  k.number("open_command", &G::open_command, "rad", Range::closed(0.1, 1.396), "");
  k.number("close_time", &G::close_time, "s", Range::positive(),
           "longest closure (it ends when the jaws stop)");
  k.number("open_time", &G::open_time, "s", Range::positive(), "");
  k.number("jaw_still_angle", &G::jaw_still_angle, "rad", Range::positive(),
           "the jaw-stop rule that ends a closure: the jaw angle within this of one reading …");
  k.number("jaw_still_time", &G::jaw_still_time, "s", Range::positive(),
           "… for this long (seconds, not steps: the same closure at any timestep)");
  k.number("slip_position", &G::slip_position, "m", Range::positive(),
           "the grasp point moving more in the jaws during a segment is I");
  k.number("slip_rotation", &G::slip_rotation, "rad", Range::positive(),
           "the needle turning more in the jaws during a segment is I");
  k.number("drop_time", &G::drop_time, "s", Range::positive(),
           "no arm holding the needle this long is D");
  return sectionOf(
      "grasp", "the jaws' physics, the closure's commands and thresholds, the hold rules", k.keys);
}

SectionSpec graspSetSection() {
  using G = GraspSetConfig;
  SectionKeys<G> k(&ConditionSettings::grasp_set);
  k.numbers("depth_mm", &G::depths_m, "mm", Range::closed(0, 5),
            "wire depth between the jaws, from the jaw tip")
      .scaled(1e-3)
      .echoAs("depths_m");
  k.numbers("tilt_deg", &G::tilts_rad, "deg", Range::closed(-90, 90), "jaw tilt")
      .scaled(kDeg)
      .echoAs("tilts_rad");
  k.numbers("roll_deg", &G::rolls_rad, "deg", Range::closed(0, 360),
            "roll about the needle tangent")
      .scaled(kDeg)
      .echoAs("rolls_rad");
  k.numbers("arc_deg", &G::arc_positions_rad, "deg", Range::closed(0, 360),
            "grasp point along the arc from the base")
      .scaled(kDeg)
      .echoAs("arc_positions_rad")
      .rangeText("non-empty, each in [0, `needle.arc_deg`]");
  return sectionOf("grasp_set", "D_grasp = the product of the lists", k.keys);
}

SectionSpec plannerSection() {
  using P = planning::PlannerConfig;
  SectionKeys<P> k(&ConditionSettings::planner);
  k.number("time_limit", &P::time_limit, "s", Range::positive(),
           "safety net only: a plan cut by time is not reproducible");
  k.number("range", &P::range, "m", Range::positive(), "object-transfer step");
  k.number("handoff_probability", &P::handoff_probability, "", Range::closed(0, 1),
           "chance a sampled motion is a handoff");
  k.flag("simplify", &P::simplify, "shortcut the solution path");
  k.number("workspace_half_extent", &P::workspace_half_extent, "m", Range::positive(),
           "needle positions are sampled in a cube of this half-size");
  k.integer("max_iterations", &P::max_iterations, 10, 10000000,
            "the planning budget (reproducible; plans take a median 144, at most ~1000)");
  return sectionOf("planner", "the handoff planner (OMPL)", k.keys);
}

SectionSpec executorSection() {
  SectionKeys<ExecutorConfig> k(&ConditionSettings::executor);
  KeySpec& type = k.custom("type", KeyType::kChoice, "",
                           "a registered executor (`src/execution/registry.hpp`); its own keys "
                           "follow");
  type.get = [](const ConditionSettings& c) -> SchemaValue { return c.executor.type; };
  k.flag("privileged", &ExecutorConfig::privileged,
         "any type: the executor may call the context's privileged `trueNeedlePose` / "
         "`trueContacts` (`true_needle_pose` / `true_contacts` in Python), the simulation's "
         "truth that no real robot has; otherwise they throw (the trial ends E). The summary "
         "flags the condition");
  return sectionOf(
      "executor",
      "which keys a section takes depends on its `type`; a section that changes the type "
      "keeps the inherited values of the keys both types take",
      k.keys, "type", true);
}

SectionSpec simulationSection() {
  using S = SimulationConfig;
  SectionKeys<S> k(&ConditionSettings::simulation);
  k.number("timestep", &S::timestep, "s", Range::closed(0.0001, 0.002), "");
  k.integer("solver_iterations", &S::solver_iterations, 1, 1000, "MuJoCo's Newton solver");
  k.number("solver_tolerance", &S::solver_tolerance, "", Range::positive(), "");
  return sectionOf("simulation", "the physics engine (changing it changes the physics)", k.keys);
}

SectionSpec motionSection() {
  using M = MotionConfig;
  SectionKeys<M> k(&ConditionSettings::motion);
  k.number("linear_speed", &M::linear_speed, "m/s", Range::closed(0.001, 0.2),
           "tool tip, or needle in transfers");
  k.number("angular_speed", &M::angular_speed, "rad/s", Range::closed(0.01, 5), "");
  k.number("outer_joint_speed", &M::outer_joint_speed, "rad/s", Range::closed(0.01, 5),
           "outer yaw and pitch, in joint moves");
  k.number("insertion_speed", &M::insertion_speed, "m/s", Range::closed(0.001, 0.5), "");
  k.number("wrist_joint_speed", &M::wrist_joint_speed, "rad/s", Range::closed(0.01, 10), "");
  k.number("settle_time", &M::settle_time, "s", Range::closed(0, 1),
           "held at the end of each trajectory");
  return sectionOf("motion", "speeds the arms move at (dVRK-realistic defaults)", k.keys);
}

SectionSpec calibrationSection() {
  using C = CalibrationConfig;
  SectionKeys<C> k(&ConditionSettings::calibration);
  k.number("sigma_base_rotation", &C::sigma_base_rotation, "rad", Range::closed(0, 0.2),
           "camera-robot registration: Gaussian angle about a random axis");
  k.number("sigma_base_translation", &C::sigma_base_translation, "m", Range::closed(0, 0.02),
           "Gaussian, each axis");
  KeySpec& joints =
      k.custom("sigma_joint_offset", KeyType::kNumberList, "rad (insertion: m)", "per joint");
  joints.range = Range::closed(0, 0.2);
  joints.list_size = 6;
  joints.list_what = "one per arm joint";
  joints.get = [](const ConditionSettings& c) -> SchemaValue {
    const auto& a = c.calibration.sigma_joint_offset;
    return std::vector<double>(a.begin(), a.end());
  };
  joints.set = [](ConditionSettings& c, const SchemaValue& v) {
    const auto& list = std::get<std::vector<double>>(v);
    std::copy(list.begin(), list.end(), c.calibration.sigma_joint_offset.begin());
  };
  k.number("scale", &C::scale, "", Range::closed(0, 10),
           "multiplies every sigma above, so that levels of one error pattern are one grid key "
           "(e.g. `calibration.scale: [0, 1, 2]`)");
  return sectionOf("calibration",
                   "error of the true arms, drawn per trial and arm (stream `calibration`)",
                   k.keys);
}

SectionSpec perturbationSection() {
  using P = PerturbationConfig;
  SectionKeys<P> k(&ConditionSettings::perturbation);
  k.choice("mode", &P::mode,
           {{"injected", PerturbationMode::kInjected}, {"physical", PerturbationMode::kPhysical}},
           "physical: nothing is injected; the release does what it does");
  k.choice("hold", &P::hold,
           {{"contact", uncertainty::PerturbationHold::kContact},
            {"attach", uncertainty::PerturbationHold::kAttach}},
           "how the receiving jaws keep the perturbed pose (`perturbation.hold` below)");
  k.flag("enabled", &P::enabled, "");
  k.number("magnitude", &P::magnitude, "rad", Range::closed(0, 1.5),
           "angle = ±(magnitude + U(-jitter, jitter))");
  k.number("jitter", &P::jitter, "rad", Range::closed(0, 0.5), "");
  k.number("p_normal", &P::p_normal, "", Range::closed(0, 1), "axis Z_p");
  k.number("p_radial", &P::p_radial, "", Range::closed(0, 1), "axis R_p");
  k.number("p_tangent", &P::p_tangent, "", Range::closed(0, 1),
           "axis T_p; the three must sum to 1");
  return sectionOf("perturbation", "at each handoff but the last", k.keys);
}

SectionSpec trackerSection() {
  using T = TrackerConfig;
  SectionKeys<T> k(&ConditionSettings::tracker);
  k.choice("type", &T::type,
           {{trackerTypeName(TrackerType::kGaussian), TrackerType::kGaussian},
            {trackerTypeName(TrackerType::kStereo), TrackerType::kStereo},
            {trackerTypeName(TrackerType::kFused), TrackerType::kFused}},
           "`gaussian`: the truth plus noise (the paper's tracker); `stereo`: renders "
           "`endo_left`/`endo_right`, segments the needle and fits its pose; `fused`: a held "
           "needle's grasp offset in the holding jaw, carried between looks by the joint "
           "readings and corrected by stereo looks (an EKF, `src/vision/fused_tracker.hpp`); a "
           "free needle as `stereo`. The stereo keys apply to `fused` too");
  const std::vector<std::string> gaussian{"gaussian"};
  // The fused tracker looks through the stereo tracker, so it reads every stereo key too.
  const std::vector<std::string> stereo{"stereo", "fused"};
  const std::vector<std::string> fused{"fused"};
  k.number("sigma_rotation", &T::sigma_rotation, "rad", Range::closed(0, 0.5),
           "angle about a random axis")
      .only(gaussian);
  k.number("sigma_depth", &T::sigma_depth, "m", Range::closed(0, 0.02),
           "along the camera's depth axis")
      .only(gaussian);
  k.number("sigma_lateral", &T::sigma_lateral, "m", Range::closed(0, 0.02), "perpendicular to it")
      .only(gaussian);
  k.integer("width", &T::width, 64, 1280, "pixels of each view").only(stereo);
  k.integer("height", &T::height, 48, 1024, "pixels of each view").only(stereo);
  k.number("image_noise", &T::image_noise, "grey levels", Range::closed(0, 64),
           "sensor noise, sigma (of 255) per pixel and channel")
      .only(stereo);
  k.number("blur", &T::blur, "px", Range::closed(0, 10), "sigma of a Gaussian blur (optics)")
      .only(stereo);
  KeySpec& specular = k.custom("specular", KeyType::kNumber, "",
                               "the needle's specular coefficient as rendered (polished steel "
                               "highlights)");
  specular.range = Range::closed(0, 1);
  specular.default_text = "the scene's";
  specular.get = [](const ConditionSettings& c) -> SchemaValue {
    if (c.tracker.specular) return *c.tracker.specular;
    return std::monostate{};
  };
  specular.set = [](ConditionSettings& c, const SchemaValue& v) {
    c.tracker.specular = std::get<double>(v);
  };
  specular.only(stereo);
  k.number("shininess", &T::shininess, "", Range::closed(0, 1), "with `specular`").only(stereo);
  k.number("hand_eye_rotation", &T::hand_eye_rotation, "rad", Range::closed(0, 0.2),
           "sigma of the camera-to-robot rotation error, drawn once per trial")
      .only(stereo);
  k.number("hand_eye_translation", &T::hand_eye_translation, "m", Range::closed(0, 0.02),
           "sigma per axis of its translation error")
      .only(stereo);
  k.flag("mask_instruments", &T::mask_instruments,
         "blank the tools' wrists and jaws before segmenting, where the robot believes them "
         "(joint readings through the nominal kinematics and bases)")
      .only(stereo);
  k.integer("particles", &T::particles, 1, 4096, "particle filter size").only(stereo);
  k.number("lost_below", &T::lost_below, "", Range::closed(0, 1),
           "confidence under which the track is lost")
      .only(stereo);
  k.integer("retries", &T::retries, 0, 100,
            "re-observations of a lost track before the correction fails (F)")
      .only(stereo);
  k.number("retry_wait", &T::retry_wait, "s", Range::closed(0, 10), "simulated time between them")
      .only(stereo);
  k.number("min_confidence", &T::min_confidence, "", Range::closed(0.01, 1),
           "stereo fits below this confidence do not update the offset (the prediction is "
           "reported)")
      .only(fused);
  k.number("max_sigma_position", &T::max_sigma_position, "m", Range::closed(0.0001, 0.05),
           "the track is lost when the reported 1-sigma of the needle's origin exceeds this")
      .only(fused);
  k.number("max_sigma_rotation", &T::max_sigma_rotation, "rad", Range::closed(0.001, 1.5),
           "likewise for its orientation")
      .only(fused);
  k.number("process_sigma_position", &T::process_sigma_position, "m", Range::closed(0, 0.01),
           "added to the offset's uncertainty at every look (creep, small slips)")
      .only(fused);
  k.number("process_sigma_rotation", &T::process_sigma_rotation, "rad", Range::closed(0, 0.5),
           "likewise, rotation")
      .only(fused);
  k.number("handoff_sigma_rotation", &T::handoff_sigma_rotation, "rad", Range::closed(0, 1.5),
           "added at a handoff (the snap and the perturbation at the release)")
      .only(fused);
  k.flag("tools", &T::tools,
         "tool localization: at every look and at each handoff's pre-grasp, both instruments "
         "are fitted in the rendered endoscope images (with the stereo keys' image noise, blur "
         "and hand-eye error) as one lumped correction per arm, and the executor's tool poses "
         "and motions go through the corrected kinematics; the receiving arm's approach is "
         "planned again from the pre-grasp look (`src/vision/tool_localization.hpp`); trials "
         "record `tool_looks` and `tool_tip_error`");
  return sectionOf(
      "tracker",
      "how the executor sees the needle; a key of another type than an explicit `type` in "
      "the same mapping is an error, inherited ones are kept and ignored",
      k.keys, "type");
}

SectionSpec sceneSection() {
  using S = SceneConfig;
  SectionKeys<S> k(&ConditionSettings::scene);
  k.choice("background", &S::background,
           {{"checker", sim::Background::kChecker}, {"tissue", sim::Background::kTissue}},
           "`checker`: MuJoCo's checkerboard, lit from above and by a bright headlight; "
           "`tissue`: a mottled, moist, pinkish-red surface (a procedural texture), a dim "
           "ambient and a spotlight at the endoscope's tip, so that the wire shows highlights "
           "(`sim::Background`)");
  return sectionOf("scene",
                   "what the endoscope sees (visual only: the physics and its fingerprint stay "
                   "the default scene's; the stereo and fused trackers and frame dumps see it)",
                   k.keys);
}

SectionSpec toleranceSection() {
  using T = ToleranceConfig;
  SectionKeys<T> k(&ConditionSettings::tolerance);
  k.number("position", &T::position, "m", Range::positive(), "");
  k.number("rotation", &T::rotation, "rad", Range::positive(), "");
  return sectionOf("tolerance", "success criterion at the goal", k.keys);
}

// A key of the document (no accessor: config.cpp reads it).
KeySpec docKey(std::string key, KeyType type, std::string default_text, std::string allowed,
               std::string echo, std::string doc) {
  KeySpec k;
  k.key = std::move(key);
  k.type = type;
  k.default_text = std::move(default_text);
  k.range_text = std::move(allowed);
  k.echo = std::move(echo);
  k.doc = std::move(doc);
  return k;
}

KeySpec docInteger(std::string key, long long lo, long long hi, std::string default_text,
                   std::string echo, std::string doc) {
  KeySpec k = docKey(std::move(key), KeyType::kInteger, std::move(default_text), "",
                     std::move(echo), std::move(doc));
  k.int_lo = lo;
  k.int_hi = hi;
  return k;
}

std::vector<SectionSpec> makeDocumentSchema() {
  using K = KeyType;
  const ExperimentConfig defaults;
  std::vector<SectionSpec> d;
  SectionSpec top{"", "the experiment file", "", false, true, 4, {}};
  top.keys = {
      docKey("name", K::kString, "", "`[A-Za-z0-9_.-]+`", "experiment.name",
             "directory of the results, `OUT/<name>/`")
          .isRequired(),
      docKey("title", K::kString, "`name`", "", "experiment.title", "table caption"),
      docKey("master_seed", K::kUint64, std::to_string(defaults.master_seed), "",
             "experiment.master_seed",
             "seed of trial *i* of condition *k* = `trialSeed(master_seed, k, i)` (`--seed` "
             "overrides)"),
      docInteger("trials", 1, kMaxTrials, std::to_string(defaults.trials), "experiment.trials",
                 "trials per condition (`--trials N` overrides)"),
      docKey("report", K::kMapping, "", "", "", "how the table is written (`report:` below)"),
      docKey("conditions", K::kList, "", "list of 1 … " + std::to_string(kMaxConditions),
             "conditions", "the rows (`conditions[]:` below); **required** unless `grid`"),
      docKey("grid", K::kMapping, "", "instead of `conditions` (not with it)", "experiment.grid",
             "the conditions are the Cartesian product of lists (`grid:` below)"),
      docKey("paper_points", K::kList, "none", "with `grid` only", "conditions[].paper",
             "the paper's figures at cells of the grid (`paper_points[]:` below)"),
  };
  d.push_back(top);

  SectionSpec report{"report", "", "", false, false, 0, {}};
  report.keys = {
      docKey("column", K::kString, "`" + defaults.report.column + "`", "", "experiment.column",
             "header of the first column, e.g. `Pert. (rad)`"),
      docKey("control", K::kMapping, "none", "", "control",
             "the control of the %-points column (`report.control:` below)"),
      docInteger("control_condition", 0, kMaxConditions - 1, "none", "control",
                 "a row of this table (index into `conditions`) is the control; not with "
                 "`control`"),
  };
  d.push_back(report);

  SectionSpec control{"report.control", "", "", false, false, 0, {}};
  control.keys = {
      docKey("label", K::kString, "", "", "control.label", "").isRequired(),
      docInteger("successes", 0, kMaxTrials, "", "control.successes",
                 "the published control (fallback)")
          .rangeText("0 … `trials`")
          .isRequired(),
      docInteger("trials", 1, kMaxTrials, "", "control.trials", "").isRequired(),
      docKey("experiment", K::kString, "none", "experiment name", "control.experiment",
             "use that experiment's measured row instead, when its results are in the same "
             "output directory"),
      docInteger("condition", 0, kMaxConditions - 1, "0", "control.condition", "which row of it"),
  };
  d.push_back(control);

  SectionSpec condition{"conditions[]", "one row", "", false, true, 1, {}};
  condition.keys = {
      docKey("label", K::kString, "", "non-empty", "conditions[].label",
             "first column of the table")
          .isRequired(),
      docKey("paper", K::kMapping, "none", "", "conditions[].paper",
             "the paper's figures, shown side by side (`paper:` below)"),
  };
  d.push_back(condition);

  SectionSpec paper{"paper", "a condition's `paper:`, and the figures of a `paper_points[]` entry",
                    "",      false,
                    false,   0,
                    {}};
  paper.keys = {
      docInteger("successes", 0, kMaxTrials, "", "conditions[].paper.successes", "")
          .rangeText("0 … `trials`")
          .isRequired(),
      docInteger("trials", 1, kMaxTrials, "the experiment's `trials`", "conditions[].paper.trials",
                 ""),
      docKey("failures", K::kMapping, "{}", "", "conditions[].paper.failures",
             "failure counts (`paper.failures:` below)"),
  };
  d.push_back(paper);

  SectionSpec failures{"paper.failures", "", "", false, false, 0, {}};
  for (char code : kFailureCodes) {
    failures.keys.push_back(docInteger(std::string(1, code), 0, kMaxTrials, "0",
                                       std::string("conditions[].paper.failures.") + code,
                                       "their sum ≤ trials − successes"));
  }
  d.push_back(failures);

  SectionSpec grid{"grid", "", "", false, false, 0, {}};
  grid.keys = {docKey("section.key", K::kList, "", "a key a condition may override",
                      "experiment.grid",
                      "its values, each checked as that key in a condition, e.g. "
                      "`perturbation.magnitude: [0.1, 0.2]`")};
  d.push_back(grid);

  SectionSpec points{"paper_points[]", "", "", false, false, 0, {}};
  points.keys = {docKey("at", K::kMapping, "",
                        "`{section.key: value}`, one value of every grid key", "", "the cell")
                     .isRequired()};
  for (const KeySpec& k : paper.keys) points.keys.push_back(k);
  d.push_back(points);

  SectionSpec include{"include", "a list file holds only this key", "", false, false, 0, {}};
  include.keys = {docKey("include", K::kList, "", "file names, relative to the list file", "",
                         "the experiment files, run in this order; names must be unique")
                      .isRequired()};
  d.push_back(include);
  return d;
}

}  // namespace

const std::vector<SectionSpec>& conditionSchema() {
  static const std::vector<SectionSpec> schema{
      needleSection(),       graspSection(),      graspSetSection(), plannerSection(),
      executorSection(),     simulationSection(), motionSection(),   calibrationSection(),
      perturbationSection(), sceneSection(),      trackerSection(),  toleranceSection()};
  return schema;
}

const std::vector<SectionSpec>& documentSchema() {
  static const std::vector<SectionSpec> schema = makeDocumentSchema();
  return schema;
}

}  // namespace needlebench::description
