#include "ceres_ik/io/observations_json.h"

#include <cstdio>
#include <string>
#include <vector>

#include "ceres_ik/io/skeleton_json.h"
#include "ceres_ik/synthetic.h"
#include "gtest/gtest.h"
#include "tests/temp_file.h"
#include "tests/test_data.h"

namespace ceres_ik {
namespace {

// Positions are written as shortest round-trip doubles: exact in mm. Unit
// conversion is one multiplication: one rounding.
constexpr double kUnitTolerance = 1e-12;
constexpr char kSource[] = "obs.json";

std::vector<ObservationFrame> RandomFrames(const Skeleton& skeleton,
                                           uint64_t seed, int num_frames) {
  Random random(seed);
  std::vector<ObservationFrame> frames;
  for (int f = 0; f < num_frames; ++f) {
    ObservationFrame frame;
    frame.frame = 10 + 3 * f;
    const Pose pose = RandomPose(skeleton, RandomPoseOptions(), &random);
    frame.observations = SyntheticObservations(
        skeleton, pose,
        SelectObservedJoints(
            skeleton, f % 2 == 0 ? ObservedSet::kAll : ObservedSet::kEnd),
        4.0, &random);
    for (JointObservation& o : frame.observations.joints) {
      if (random.Uniform() < 0.3) o.weight = random.Uniform(0.1, 5.0);
    }
    frames.push_back(frame);
  }
  return frames;
}

void ExpectSameFrames(const std::vector<ObservationFrame>& a,
                      const std::vector<ObservationFrame>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t f = 0; f < a.size(); ++f) {
    EXPECT_EQ(a[f].frame, b[f].frame);
    ASSERT_EQ(a[f].observations.joints.size(), b[f].observations.joints.size());
    for (size_t i = 0; i < a[f].observations.joints.size(); ++i) {
      const JointObservation& oa = a[f].observations.joints[i];
      const JointObservation& ob = b[f].observations.joints[i];
      EXPECT_EQ(oa.joint, ob.joint);
      EXPECT_EQ(oa.position, ob.position);
      EXPECT_EQ(oa.weight, ob.weight);
    }
  }
}

TEST(ObservationsJson, RoundTrip) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  const std::vector<ObservationFrame> frames = RandomFrames(hand, 1, 4);
  const std::string text = ObservationsToJson(hand, frames);
  std::vector<ObservationFrame> parsed;
  std::string error;
  ASSERT_TRUE(ParseObservationsJson(text, kSource, hand, &parsed, &error))
      << error;
  ExpectSameFrames(frames, parsed);
  for (const ObservationFrame& frame : parsed) {
    EXPECT_TRUE(ValidateObservations(hand, frame.observations, &error))
        << error;
  }
}

TEST(ObservationsJson, SaveAndLoad) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  const std::vector<ObservationFrame> frames = RandomFrames(hand, 2, 2);
  const std::string path =
      ::testing::TempDir() + "/observations_json_test.json";
  std::string error;
  ASSERT_TRUE(SaveObservationsJson(hand, frames, path, &error)) << error;
  std::vector<ObservationFrame> loaded;
  ASSERT_TRUE(LoadObservationsJson(path, hand, &loaded, &error)) << error;
  ExpectSameFrames(frames, loaded);
  std::remove(path.c_str());
  EXPECT_FALSE(
      LoadObservationsJson("/no/such/obs.json", hand, &loaded, &error));
  EXPECT_NE(error.find("/no/such/obs.json"), std::string::npos) << error;
  EXPECT_FALSE(SaveObservationsJson(hand, frames, "/no/such/obs.json", &error));
}

TEST(ObservationsJson, SingleFrameShorthandAndUnits) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  const std::string text =
      "{\"units\": {\"length\": \"cm\"}, \"joints\": ["
      "{\"name\": \"index_tip\", \"position\": [1, 2, 3], \"weight\": 2.5},"
      "{\"name\": \"wrist\", \"position\": [0.5, 0, -1]}]}";
  std::vector<ObservationFrame> frames;
  std::string error;
  ASSERT_TRUE(ParseObservationsJson(text, kSource, hand, &frames, &error))
      << error;
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].frame, 0);
  const std::vector<JointObservation>& o = frames[0].observations.joints;
  ASSERT_EQ(o.size(), 2u);
  EXPECT_EQ(o[0].joint, hand.FindJoint("index_tip"));
  EXPECT_LT((o[0].position - Eigen::Vector3d(10, 20, 30)).norm(),
            kUnitTolerance);
  EXPECT_EQ(o[0].weight, 2.5);
  EXPECT_EQ(o[1].joint, Skeleton::kRoot);
  EXPECT_LT((o[1].position - Eigen::Vector3d(5, 0, -10)).norm(),
            kUnitTolerance);
  EXPECT_EQ(o[1].weight, 1.0);

  // Metres, and frame numbers default to the index.
  const std::string metres =
      "{\"units\": {\"length\": \"m\"}, \"frames\": ["
      "{\"joints\": [{\"name\": \"wrist\", \"position\": [0.1, 0, 0]}]},"
      "{\"frame\": 7, \"joints\": [{\"name\": \"wrist\", \"position\": [0, "
      "0.2, 0]}]}]}";
  ASSERT_TRUE(ParseObservationsJson(metres, kSource, hand, &frames, &error))
      << error;
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].frame, 0);
  EXPECT_EQ(frames[1].frame, 7);
  EXPECT_LT(
      (frames[1].observations.joints[0].position - Eigen::Vector3d(0, 200, 0))
          .norm(),
      kUnitTolerance);
}

struct BadCase {
  std::string text;
  std::vector<std::string> parts;
};

std::string Frame(const std::string& joints) {
  return "{\"frames\": [{\"joints\": [{\"name\": \"wrist\", \"position\": "
         "[0, 0, 0]}]}, {\"joints\": " +
         joints + "}]}";
}

TEST(ObservationsJson, MalformedInputNamesSourceAndPath) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  const std::vector<BadCase> cases = {
      {"[]", {"obs.json: /: expected a JSON object"}},
      {"{}", {"obs.json: /: missing field 'frames'"}},
      {"{\"frames\": []}", {"/frames", "non-empty"}},
      {"{\"frames\": {}}", {"/frames", "non-empty array"}},
      {"{\"frames\": [3]}", {"/frames/0", "expected a JSON object"}},
      {"{\"frames\": [{}]}", {"/frames/0", "missing field 'joints'"}},
      {"{\"joints\": [], \"frames\": []}", {"either 'frames'"}},
      {"{\"format\": \"ceres_ik/skeleton\", \"joints\": []}", {"/format"}},
      {"{\"version\": 3, \"joints\": []}", {"/version", "unsupported"}},
      {"{\"units\": {\"length\": \"ft\"}, \"joints\": []}",
       {"/units/length", "unknown length unit 'ft'"}},
      // Empty frames.
      {"{\"joints\": []}", {"/joints", "empty frame"}},
      {Frame("[]"), {"/frames/1/joints", "empty frame"}},
      {Frame("{}"), {"/frames/1/joints", "expected an array"}},
      // Joints.
      {Frame("[5]"), {"/frames/1/joints/0", "expected a JSON object"}},
      {Frame("[{\"position\": [0, 0, 0]}]"),
       {"/frames/1/joints/0", "missing field 'name'"}},
      {Frame("[{\"name\": \"elbow\", \"position\": [0, 0, 0]}]"),
       {"/frames/1/joints/0/name", "unknown joint 'elbow'", "'hand'"}},
      {Frame("[{\"name\": \"wrist\", \"position\": [0, 0, 0]}, {\"name\": "
             "\"index_tip\", \"position\": [1, 0, 0]}, {\"name\": \"wrist\", "
             "\"position\": [2, 0, 0]}]"),
       {"/frames/1/joints/2/name", "'wrist' already observed",
        "/frames/1/joints/0"}},
      {Frame("[{\"name\": \"wrist\"}]"),
       {"/frames/1/joints/0", "missing field 'position'"}},
      {Frame("[{\"name\": \"wrist\", \"position\": [0, 0]}]"),
       {"/frames/1/joints/0/position", "3 numbers"}},
      {Frame("[{\"name\": \"wrist\", \"position\": [0, null, 0]}]"),
       {"/frames/1/joints/0/position/1", "expected a number"}},
      // Weights.
      {Frame("[{\"name\": \"wrist\", \"position\": [0, 0, 0], \"weight\": 0}]"),
       {"/frames/1/joints/0/weight", "> 0"}},
      {Frame(
           "[{\"name\": \"wrist\", \"position\": [0, 0, 0], \"weight\": -1}]"),
       {"/frames/1/joints/0/weight", "> 0"}},
      {Frame("[{\"name\": \"wrist\", \"position\": [0, 0, 0], \"weight\": "
             "\"1\"}]"),
       {"/frames/1/joints/0/weight", "expected a number"}},
  };
  for (const BadCase& c : cases) {
    std::vector<ObservationFrame> frames(3);
    std::string error;
    EXPECT_FALSE(ParseObservationsJson(c.text, kSource, hand, &frames, &error))
        << c.text;
    EXPECT_TRUE(frames.empty()) << "frames not cleared for " << c.text;
    EXPECT_EQ(error.rfind(std::string(kSource) + ":", 0), 0u) << error;
    for (const std::string& part : c.parts) {
      EXPECT_NE(error.find(part), std::string::npos)
          << "'" << error << "' lacks '" << part << "'";
    }
  }
}

// Issue 19: unknown keys were ignored (a "unit" typo read metres as
// millimetres) and "frame": 4294967301 was reported as 5.
TEST(ObservationsJson, UnknownFieldsAndIntegerOverflowAreErrors) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  const std::string typo = testing_io::WriteTestFile(
      "obs_unit_typo.json",
      "{\"unit\": {\"length\": \"m\"}, \"joints\": [{\"name\": "
      "\"wrist\", \"position\": [0, 0, 0]}]}");
  std::vector<ObservationFrame> frames;
  std::string error;
  EXPECT_FALSE(LoadObservationsJson(typo, hand, &frames, &error));
  EXPECT_EQ(error, typo +
                       ": /: unknown field 'unit' (expected format, version, "
                       "description, units, frames, joints, comment)");
  const std::vector<BadCase> cases = {
      {Frame("[{\"name\": \"wrist\", \"position\": [0, 0, 0], "
             "\"wieght\": 2}]"),
       {"/frames/1/joints/0: unknown field 'wieght'"}},
      {"{\"frames\": [{\"frame\": 1, \"time\": 0.1, \"joints\": []}]}",
       {"/frames/0: unknown field 'time'"}},
      {"{\"frames\": [{\"frame\": 4294967301, \"joints\": [{\"name\": "
       "\"wrist\", \"position\": [0, 0, 0]}]}]}",
       {"/frames/0/frame: integer out of range"}},
  };
  for (const BadCase& c : cases) {
    EXPECT_FALSE(ParseObservationsJson(c.text, kSource, hand, &frames, &error))
        << c.text;
    for (const std::string& part : c.parts) {
      EXPECT_NE(error.find(part), std::string::npos)
          << "'" << error << "' lacks '" << part << "'";
    }
  }
}

TEST(ObservationsJson, NonFiniteNumbersAreRejected) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  // 1e999 overflows a double: rejected with its line (the JSON parser stops
  // there, before any path exists).
  const std::string overflow =
      "{\"joints\": [\n"
      "  {\"name\": \"wrist\", \"position\": [0, 0, 0]},\n"
      "  {\"name\": \"index_tip\", \"position\": [1e999, 0, 0]}\n"
      "]}\n";
  std::vector<ObservationFrame> frames;
  std::string error;
  EXPECT_FALSE(ParseObservationsJson(overflow, kSource, hand, &frames, &error));
  EXPECT_EQ(error.rfind("obs.json:3:", 0), 0u) << error;
  EXPECT_NE(error.find("1e999"), std::string::npos) << error;
  EXPECT_TRUE(frames.empty());
  // NaN and Infinity are not JSON: syntax errors with their line.
  for (const char* bad : {"NaN", "Infinity", "-Infinity"}) {
    const std::string text =
        "{\"joints\": [\n{\"name\": \"wrist\", \"position\": [" +
        std::string(bad) + ", 0, 0]}]}";
    EXPECT_FALSE(ParseObservationsJson(text, kSource, hand, &frames, &error));
    EXPECT_EQ(error.rfind("obs.json:2:", 0), 0u) << error;
  }
  // A weight that overflows.
  EXPECT_FALSE(ParseObservationsJson(
      "{\"joints\": [{\"name\": \"wrist\", \"position\": [0, 0, 0], "
      "\"weight\": 1e400}]}",
      kSource, hand, &frames, &error));
  EXPECT_NE(error.find("1e400"), std::string::npos) << error;
}

TEST(ObservationsJson, FuzzedInputDoesNotCrash) {
  const Skeleton hand = LoadProjectSkeleton("hand.json");
  const std::string original =
      ObservationsToJson(hand, RandomFrames(hand, 3, 2));
  Random random(99);
  int accepted = 0;
  constexpr int kMutations = 2000;
  for (int m = 0; m < kMutations; ++m) {
    std::string text = original;
    if (m % 4 == 0) {
      text = text.substr(0, random.Next() % text.size());
    } else {
      static const char kJsonChars[] = "{}[]\",:-.0123456789eE \n";
      for (int f = 0; f < 1 + static_cast<int>(random.Next() % 3); ++f) {
        text[random.Next() % text.size()] =
            random.Uniform() < 0.5
                ? static_cast<char>(random.Next() & 0xFF)
                : kJsonChars[random.Next() % (sizeof(kJsonChars) - 1)];
      }
    }
    std::vector<ObservationFrame> frames;
    std::string error;
    if (ParseObservationsJson(text, "fuzz", hand, &frames, &error)) {
      ++accepted;
      for (const ObservationFrame& frame : frames) {
        ASSERT_TRUE(ValidateObservations(hand, frame.observations, &error))
            << error;
      }
    } else {
      ASSERT_EQ(error.rfind("fuzz", 0), 0u) << error;
    }
  }
  EXPECT_GT(accepted, 0);
  EXPECT_LT(accepted, kMutations);
}

}  // namespace
}  // namespace ceres_ik
