#include <meltsim/solver/state_archive.hpp>

namespace meltsim::solver {

void StateArchive::text(const std::string& name, std::string& s) {
  std::vector<std::uint8_t> v(s.begin(), s.end());
  array(name, v);
  if (loading_) s.assign(v.begin(), v.end());
}

double StateArchive::number(const std::string& key) const {
  const auto it = entries_.find(key);
  if (it == entries_.end() || it->second.count != 1) throw std::runtime_error("checkpoint: no number '" + key + "'");
  const auto* b = it->second.bytes.data();
  const auto get = [b](auto v) {
    std::memcpy(&v, b, sizeof v);
    return double(v);
  };
  switch (it->second.type) {
    case Type::f64: return get(double());
    case Type::f32: return get(float());
    case Type::i32: return get(std::int32_t());
    case Type::u32: return get(std::uint32_t());
    case Type::u64: return get(std::uint64_t());
    case Type::u8: return get(std::uint8_t());
  }
  return 0;
}

const StateArchive::Entry& StateArchive::find(const std::string& key, Type type) const {
  const auto it = entries_.find(key);
  if (it == entries_.end())
    throw std::runtime_error("checkpoint: no '" + key + "' (written by another version of meltsim?)");
  if (it->second.type != type) throw std::runtime_error("checkpoint: '" + key + "' has another type than expected");
  return it->second;
}

}  // namespace meltsim::solver
