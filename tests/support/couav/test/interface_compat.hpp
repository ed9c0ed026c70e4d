// Interface compatibility, the `buf breaking` idea: what a change of idl/control.proto or
// idl/couav.idl breaks for a client or a peer built against the descriptors committed in
// idl/compat/ (docs/CONTRIBUTING.md, "Changing an interface"). Additions never break.
#pragma once

#include <google/protobuf/descriptor.pb.h>

#include <string>
#include <vector>

namespace couav::test {

/// The breaking differences from `before` to `after`, one sentence each naming the element: a
/// message, field, enum, enum value, service or method removed (a removed field whose number
/// is reserved is not a break); a field renumbered, renamed, retyped or relabelled; an enum
/// value renamed; a method's request or reply type, or its streaming, changed.
std::vector<std::string> proto_breaks(const google::protobuf::FileDescriptorProto& before,
                                      const google::protobuf::FileDescriptorProto& after);

/// The DDS types of an IDL text as lines, in file order: "struct M::Name { type field; ... }"
/// and "const M::Name = value" (M the modules), comments and spacing normalised away.
std::vector<std::string> idl_listing(const std::string& idl);

/// The breaking differences from `before` to `after` (idl_listing lines): a struct removed or
/// its fields changed in any way (a final struct's CDR is positional: even a field appended
/// makes the old readers refuse the new samples), a constant removed or its value changed.
std::vector<std::string> idl_breaks(const std::vector<std::string>& before,
                                    const std::vector<std::string>& after);

}  // namespace couav::test
