//===- polymorphic.h - tagged dispatch over implementations -----*- C++ -*-===//
//
// Polymorphic<T> holds host objects implementing an interface T and gives
// each a tag. dispatch(tag, f) records `luisa.switch %tag interface "T"`
// with one case per registered implementation, each running f on that
// implementation's host object (whose methods record DSL code): device-side
// virtual calls without function pointers (LuisaRender paper, Listing 11).
// With one implementation there is nothing to switch on: f runs directly.
// Dispatching a tag outside the dispatched set is undefined behaviour;
// $break and $continue cannot leave the dispatched lambda.
//
//   Polymorphic<Material> materials{"Material"};
//   uint diffuse = materials.emplace<Diffuse>(albedo);
//   materials.dispatch(tag, [&](const Material *m) { color = m->eval(wo); });
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/builtin.h"
#include "luisa/dsl/stmt.h"

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace luisa::compute {

template <typename T>
class Polymorphic {
public:
  /// `interface` names the dispatches in the IR (`interface "Material"`).
  explicit Polymorphic(std::string interface = "polymorphic")
      : _interface{std::move(interface)} {}

  /// Adds an implementation; returns its tag (0, 1, 2, ... in order).
  uint32_t emplace(std::unique_ptr<T> impl) {
    _impls.push_back(std::move(impl));
    return static_cast<uint32_t>(_impls.size() - 1);
  }
  template <typename Impl, typename... Args>
    requires std::derived_from<Impl, T>
  uint32_t emplace(Args &&...args) {
    return emplace(std::make_unique<Impl>(std::forward<Args>(args)...));
  }

  [[nodiscard]] size_t size() const noexcept { return _impls.size(); }
  [[nodiscard]] bool empty() const noexcept { return _impls.empty(); }
  [[nodiscard]] const T *impl(uint32_t tag) const { return _impls.at(tag).get(); }
  [[nodiscard]] const std::string &interface() const noexcept {
    return _interface;
  }

  /// Records `f(impl)` for the implementation `tag` selects, over every
  /// registered implementation.
  template <typename Tag, typename F>
    requires std::is_integral_v<expr_value_t<Tag>>
  void dispatch(const Tag &tag, F &&f,
                SourceLocation location = SourceLocation::current()) const {
    std::vector<uint32_t> all(_impls.size());
    for (uint32_t i = 0; i < all.size(); ++i)
      all[i] = i;
    dispatch(tag, all, std::forward<F>(f), location);
  }

  /// Records `f(impl)` for the implementation `tag` selects, among `tags`
  /// only (those a scene actually uses, for example).
  template <typename Tag, typename F>
    requires std::is_integral_v<expr_value_t<Tag>>
  void dispatch(const Tag &tag, std::span<const uint32_t> tags, F &&f,
                SourceLocation location = SourceLocation::current()) const {
    if (tags.empty())
      throw DslError(std::string(location.file_name()) + ":" +
                     std::to_string(location.line()) + ": dispatch over no " +
                     _interface + " implementation");
    for (uint32_t t : tags)
      if (t >= _impls.size())
        throw DslError(std::string(location.file_name()) + ":" +
                       std::to_string(location.line()) + ": tag " +
                       std::to_string(t) + " is not a registered " +
                       _interface + " implementation");
    // $break and $continue inside f would leave a loop around the dispatch
    // with one implementation but only the hidden switch with several, so
    // they are rejected either way.
    detail::FunctionBuilder *b = detail::builder();
    std::string what = "a Polymorphic<" + _interface + ">::dispatch";
    auto run = [&](uint32_t t) {
      b->begin_opaque_scope(what);
      f(impl(t));
      b->end_opaque_scope();
    };
    if (tags.size() == 1) {
      run(tags.front());
      return;
    }
    b->switch_begin(detail::convert<uint>(tag), location);
    for (uint32_t t : tags)
      b->switch_case(t, [&] { run(t); }, location);
    b->switch_default([&] { unreachable(location); }, location);
    b->switch_end(_interface);
  }

private:
  std::string _interface;
  std::vector<std::unique_ptr<T>> _impls;
};

} // namespace luisa::compute
