// The interfaces others build against (idl/control.proto for gRPC clients, idl/couav.idl for
// DDS peers) change only compatibly: the compiled ones against the descriptors committed in
// idl/compat/, and the checker itself on copies edited to break. After a deliberate change,
// `COUAV_UPDATE_INTERFACES=1 build/release/tests/interface_compat_test` rewrites the committed
// descriptors (docs/CONTRIBUTING.md, "Changing an interface"; CHANGELOG.md says what changed).
#include "couav/test/interface_compat.hpp"

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "couav/control/control.pb.h"

namespace {

namespace pb = google::protobuf;
using couav::test::idl_breaks;
using couav::test::idl_listing;
using couav::test::proto_breaks;

const std::string kCompat = std::string(COUAV_SOURCE_DIR) + "/idl/compat/";

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

bool updating() {
  const char* v = std::getenv("COUAV_UPDATE_INTERFACES");  // NOLINT(concurrency-mt-unsafe)
  return v != nullptr && std::string(v) == "1";
}

pb::FileDescriptorProto compiled_proto() {
  pb::FileDescriptorProto file;
  couav::control::StartRequest::descriptor()->file()->CopyTo(&file);
  return file;
}

pb::FileDescriptorProto committed_proto() {
  pb::FileDescriptorProto file;
  EXPECT_TRUE(pb::TextFormat::ParseFromString(read(kCompat + "control.proto.txtpb"), &file))
      << kCompat << "control.proto.txtpb";
  return file;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

pb::FieldDescriptorProto* field(pb::FileDescriptorProto& f, const std::string& message,
                                const std::string& name) {
  for (auto& m : *f.mutable_message_type()) {
    if (m.name() != message) continue;
    for (auto& x : *m.mutable_field()) {
      if (x.name() == name) return &x;
    }
  }
  ADD_FAILURE() << message << "." << name << " not found";
  static pb::FieldDescriptorProto none;
  return &none;
}

bool any_says(const std::vector<std::string>& breaks, const std::string& part) {
  for (const auto& b : breaks) {
    if (b.find(part) != std::string::npos) return true;
  }
  return false;
}

TEST(InterfaceCompat, ControlProtoIsCompatibleWithItsCommittedDescriptor) {
  if (updating()) {
    std::string text;
    ASSERT_TRUE(pb::TextFormat::PrintToString(compiled_proto(), &text));
    std::ofstream(kCompat + "control.proto.txtpb") << text;
  }
  for (const auto& b : proto_breaks(committed_proto(), compiled_proto())) ADD_FAILURE() << b;
}

TEST(InterfaceCompat, CouavIdlIsCompatibleWithItsCommittedListing) {
  const auto now = idl_listing(read(std::string(COUAV_SOURCE_DIR) + "/idl/couav.idl"));
  ASSERT_GT(now.size(), 20U);  // every struct and constant of the file, not a parse that failed
  if (updating()) {
    std::ofstream out(kCompat + "couav.idl.txt");
    for (const auto& line : now) out << line << "\n";
  }
  const auto before = lines_of(read(kCompat + "couav.idl.txt"));
  ASSERT_FALSE(before.empty()) << kCompat << "couav.idl.txt";
  for (const auto& b : idl_breaks(before, now)) ADD_FAILURE() << b;
}

TEST(InterfaceCompat, TheProtoCheckerFindsEachKindOfBreakInAnEditedCopy) {
  const auto before = compiled_proto();
  EXPECT_TRUE(proto_breaks(before, before).empty());
  auto after = before;
  field(after, "StartRequest", "seed")->set_number(15);
  EXPECT_TRUE(any_says(proto_breaks(before, after), "field StartRequest.seed renumbered 5 -> 15"));

  after = before;
  field(after, "StartRequest", "seed")->set_type(pb::FieldDescriptorProto::TYPE_STRING);
  EXPECT_TRUE(any_says(proto_breaks(before, after), "field StartRequest.seed retyped"));

  after = before;
  field(after, "StartRequest", "seed")->set_name("scenario_seed");
  EXPECT_TRUE(any_says(proto_breaks(before, after), "renamed to scenario_seed"));

  after = before;
  auto* start = after.mutable_message_type(0);
  for (auto& m : *after.mutable_message_type()) {
    if (m.name() == "StartRequest") start = &m;
  }
  start->mutable_field()->RemoveLast();  // eval_seed, 7
  EXPECT_TRUE(any_says(proto_breaks(before, after), "StartRequest.eval_seed = 7 removed"));
  auto* range = start->add_reserved_range();  // reserved: a removal that breaks nobody
  range->set_start(7);
  range->set_end(8);
  EXPECT_TRUE(proto_breaks(before, after).empty());

  after = before;
  for (auto& s : *after.mutable_service()) {
    for (auto& m : *s.mutable_method()) {
      if (m.name() == "WatchStatus") m.set_server_streaming(false);
    }
  }
  EXPECT_TRUE(
      any_says(proto_breaks(before, after), "RunControl.WatchStatus changed its streaming"));

  after = before;
  for (auto& e : *after.mutable_enum_type()) {
    if (e.name() == "RunState") e.mutable_value()->RemoveLast();
  }
  EXPECT_TRUE(any_says(proto_breaks(before, after), "enum value RunState.RUN_STATE_FAILED"));

  after = before;  // additions are compatible
  field(after, "StartRequest", "seed");
  auto* added = after.add_message_type();
  added->set_name("SomethingNew");
  EXPECT_TRUE(proto_breaks(before, after).empty());
}

TEST(InterfaceCompat, TheIdlCheckerFindsAChangedStructAndAConstantButNotAnAddition) {
  const std::string idl =
      "module couav { module msg {\n"
      "const unsigned long kMaxTasks = 1000;  // a bound\n"
      "struct Clock {\n  string run_id;\n  long step;  // the step\n};\n"
      "module lifecycle { const octet kActive = 3; };\n"
      "}; };\n";
  const auto before = idl_listing(idl);
  ASSERT_EQ(before,
            (std::vector<std::string>{"const couav::msg::kMaxTasks = 1000",
                                      "struct couav::msg::Clock { string run_id;long step; }",
                                      "const couav::msg::lifecycle::kActive = 3"}));
  std::string edited = idl;
  edited.replace(edited.find("long step"), 9, "double step");
  EXPECT_TRUE(
      any_says(idl_breaks(before, idl_listing(edited)), "struct couav::msg::Clock changed"));
  edited = idl;
  edited.replace(edited.find("1000"), 4, "500");
  EXPECT_TRUE(any_says(idl_breaks(before, idl_listing(edited)), "kMaxTasks changed"));
  edited = idl;
  edited.insert(edited.find("module lifecycle"), "struct Added { long x; };\n");
  EXPECT_TRUE(idl_breaks(before, idl_listing(edited)).empty());
}

}  // namespace
