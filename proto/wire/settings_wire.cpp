// ControllerSettings <-> core::MppiSettings, driven by core::settingSpecs() through protobuf
// reflection: a setting's proto field carries its name, so no setting is listed here.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <stdexcept>

#include "proto/wire/wire.hpp"

namespace mppi::wire {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

const FieldDescriptor* fieldFor(const core::SettingSpec& spec) {
  const FieldDescriptor* f = v1::ControllerSettings::descriptor()->FindFieldByName(spec.name);
  if (f == nullptr || f->is_repeated()) return nullptr;
  switch (spec.kind) {
    case core::SettingKind::kInteger: return f->cpp_type() == FieldDescriptor::CPPTYPE_INT32 ? f : nullptr;
    case core::SettingKind::kReal: return f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE ? f : nullptr;
    case core::SettingKind::kSeed: return f->cpp_type() == FieldDescriptor::CPPTYPE_UINT64 ? f : nullptr;
    case core::SettingKind::kDiagonal:
      return f->message_type() == v1::ControlDiagonal::descriptor() ? f : nullptr;
    case core::SettingKind::kChoice:  // enum value i + 1 is choice i (0 is UNSPECIFIED)
      return f->cpp_type() == FieldDescriptor::CPPTYPE_ENUM &&
                     f->enum_type()->value_count() == static_cast<int>(spec.choices.size()) + 1
                 ? f
                 : nullptr;
  }
  return nullptr;
}

const FieldDescriptor& requireField(const core::SettingSpec& spec) {
  const FieldDescriptor* f = fieldFor(spec);
  if (f == nullptr) throw std::logic_error(std::string("ControllerSettings has no field for setting ") + spec.name);
  return *f;
}

v1::ControlDiagonal diagonalMessage(const core::Control& c) {
  v1::ControlDiagonal d;
  d.set_thrust(c.thrust);
  d.set_body_rate_x(c.body_rate.x);
  d.set_body_rate_y(c.body_rate.y);
  d.set_body_rate_z(c.body_rate.z);
  return d;
}

void setField(const core::MppiSettings& settings, const core::SettingSpec& spec, v1::ControllerSettings* out) {
  auto& s = const_cast<core::MppiSettings&>(settings);  // the accessors only read here
  const FieldDescriptor& f = requireField(spec);
  const auto* r = out->GetReflection();
  switch (spec.kind) {
    case core::SettingKind::kInteger: r->SetInt32(out, &f, *spec.integer(s)); break;
    case core::SettingKind::kReal: r->SetDouble(out, &f, *spec.real(s)); break;
    case core::SettingKind::kSeed: r->SetUInt64(out, &f, *spec.seed(s)); break;
    case core::SettingKind::kDiagonal: r->MutableMessage(out, &f)->CopyFrom(diagonalMessage(*spec.diagonal(s))); break;
    case core::SettingKind::kChoice: r->SetEnumValue(out, &f, spec.get_choice(s) + 1); break;
  }
}

}  // namespace

void toProto(const core::MppiSettings& s, v1::ControllerSettings* out) {
  for (const core::SettingSpec& spec : core::settingSpecs()) setField(s, spec, out);
}

void toProto(const core::MppiSettings& s, const std::vector<std::string>& names, v1::ControllerSettings* out) {
  for (const std::string& name : names) {
    const core::SettingSpec* spec = core::findSetting(name);
    if (spec == nullptr) throw std::invalid_argument("no setting named " + name);
    setField(s, *spec, out);
  }
}

void applyProto(const v1::ControllerSettings& in, core::MppiSettings* s) {
  const auto* r = in.GetReflection();
  for (const core::SettingSpec& spec : core::settingSpecs()) {
    const FieldDescriptor& f = requireField(spec);
    if (!r->HasField(in, &f)) continue;
    switch (spec.kind) {
      case core::SettingKind::kInteger: *spec.integer(*s) = r->GetInt32(in, &f); break;
      // A double beyond float's range becomes inf here and fails validation by name.
      case core::SettingKind::kReal: *spec.real(*s) = static_cast<float>(r->GetDouble(in, &f)); break;
      case core::SettingKind::kSeed: *spec.seed(*s) = r->GetUInt64(in, &f); break;
      // UNSPECIFIED (or an unknown number) becomes -1 and fails validation by name.
      case core::SettingKind::kChoice: {
        const int v = r->GetEnumValue(in, &f);
        spec.set_choice(*s, v >= 1 && v <= static_cast<int>(spec.choices.size()) ? v - 1 : -1);
        break;
      }
      case core::SettingKind::kDiagonal: {
        // Entries left unset keep the value the settings already hold (see ControlDiagonal).
        const auto& d = static_cast<const v1::ControlDiagonal&>(r->GetMessage(in, &f));
        core::Control& c = *spec.diagonal(*s);
        if (d.has_thrust()) c.thrust = static_cast<float>(d.thrust());
        if (d.has_body_rate_x()) c.body_rate.x = static_cast<float>(d.body_rate_x());
        if (d.has_body_rate_y()) c.body_rate.y = static_cast<float>(d.body_rate_y());
        if (d.has_body_rate_z()) c.body_rate.z = static_cast<float>(d.body_rate_z());
        break;
      }
    }
  }
}

std::vector<std::string> settingsMissingFromProto() {
  std::vector<std::string> missing;
  for (const core::SettingSpec& spec : core::settingSpecs())
    if (fieldFor(spec) == nullptr) missing.push_back(spec.name);
  return missing;
}

}  // namespace mppi::wire
