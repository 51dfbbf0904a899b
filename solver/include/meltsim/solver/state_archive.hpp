#pragma once
// The state of a running simulation as named, typed arrays: what a checkpoint holds. Every module
// writes and reads its state through one function, `checkpoint(StateArchive&)`, that names each member
// once: saving and loading cannot drift apart. The file format (HDF5) is postprocess' concern.
#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace meltsim::solver {

class StateArchive {
 public:
  enum class Type : std::uint8_t { f64, f32, i32, u32, u64, u8 };
  struct Entry {
    Type type = Type::f64;
    std::size_t count = 0;
    std::vector<unsigned char> bytes;
  };

  StateArchive() = default;
  // An archive to load from (the entries read back from a checkpoint file).
  explicit StateArchive(std::map<std::string, Entry> entries) : entries_(std::move(entries)), loading_(true) {}

  bool loading() const { return loading_; }
  const std::map<std::string, Entry>& entries() const { return entries_; }

  // Names below this prefix while the returned guard lives: ar.scope("dem") makes "x" "dem/x".
  class Scope {
   public:
    Scope(StateArchive& ar, const std::string& name) : ar_(ar), size_(ar.prefix_.size()) { ar.prefix_ += name + "/"; }
    ~Scope() { ar_.prefix_.resize(size_); }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    StateArchive& ar_;
    std::size_t size_;
  };
  Scope scope(const std::string& name) { return Scope(*this, name); }

  // Saves `v`, or replaces it with the saved array (resized to it). `stride` values per element of
  // T (e.g. 3 doubles per Vec3): T must be trivially copyable and made of `stride` Element values.
  template <class Element, class T, class Allocator>
  void array_of(const std::string& name, std::vector<T, Allocator>& v, std::size_t stride) {
    // plain values or fixed-size Eigen vectors (contiguous doubles), copied as bytes
    if (sizeof(T) != stride * sizeof(Element)) throw std::logic_error("StateArchive: " + name + ": bad stride");
    const std::string key = prefix_ + name;
    if (!loading_) {
      Entry& e = entries_[key];
      e.type = type_of<Element>(), e.count = v.size() * stride;
      e.bytes.assign(reinterpret_cast<const unsigned char*>(v.data()),
                     reinterpret_cast<const unsigned char*>(v.data()) + v.size() * sizeof(T));
      return;
    }
    const Entry& e = find(key, type_of<Element>());
    if (e.count % stride) throw std::runtime_error("checkpoint: " + key + " has a size that does not fit its type");
    v.resize(e.count / stride);
    if (!v.empty()) std::memcpy(v.data(), e.bytes.data(), v.size() * sizeof(T));
  }
  template <class T, class Allocator>
  void array(const std::string& name, std::vector<T, Allocator>& v) {
    array_of<T>(name, v, 1);
  }
  // One value (a bool or an enum as its underlying integer).
  template <class T>
  void value(const std::string& name, T& x) {
    using Stored = std::conditional_t<std::is_same_v<T, bool>, std::uint8_t,
                   std::conditional_t<std::is_enum_v<T>, std::int32_t,
                   std::conditional_t<std::is_same_v<T, std::size_t>, std::uint64_t, T>>>;
    std::vector<Stored> v{Stored(x)};
    array(name, v);
    if (loading_) {
      if (v.size() != 1) throw std::runtime_error("checkpoint: " + prefix_ + name + " is not one value");
      x = T(v[0]);
    }
  }
  void text(const std::string& name, std::string& s);
  // Loading: true when the archive has this name (optional members of later versions).
  bool has(const std::string& name) const { return entries_.count(prefix_ + name) > 0; }
  // A saved single number by its full name (either mode), e.g. number("dem/steps").
  double number(const std::string& key) const;

 private:
  template <class E>
  static constexpr Type type_of() {
    if constexpr (std::is_same_v<E, double>) return Type::f64;
    else if constexpr (std::is_same_v<E, float>) return Type::f32;
    else if constexpr (std::is_same_v<E, std::int32_t>) return Type::i32;
    else if constexpr (std::is_same_v<E, std::uint32_t>) return Type::u32;
    else if constexpr (std::is_same_v<E, std::uint64_t> || std::is_same_v<E, unsigned long>) return Type::u64;
    else if constexpr (std::is_same_v<E, std::uint8_t>) return Type::u8;
    else static_assert(sizeof(E) == 0, "StateArchive: unsupported element type");
  }
  const Entry& find(const std::string& key, Type type) const;

  std::map<std::string, Entry> entries_;
  std::string prefix_;
  bool loading_ = false;
};

}  // namespace meltsim::solver
