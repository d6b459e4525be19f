//===- Pipelines.cpp - the named pass pipelines ---------------------------===//
//
// --luisa-default-pipeline and --luisa-fast-compile-pipeline; the order and
// the reasons for it are in docs/passes.md.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "mlir/IR/Builders.h"
#include "mlir/IR/BuiltinAttributes.h"
#include "mlir/Pass/PassManager.h"
#include "mlir/Pass/PassRegistry.h"
#include "mlir/Transforms/Passes.h"

#include <cstdlib>
#include <mutex>
#include <utility>

using namespace mlir;

void luisa::ir::buildDefaultPipeline(OpPassManager &pm) {
  // Devirtualize first: the cases it removes are code no later pass needs
  // to look at. Smallest scopes next, so that variables local to a loop body
  // are visibly so; then hoist invariants before unrolling copies them;
  // clean up what unrolling exposed (constant induction values fold, and
  // switches on them devirtualize); hoist again what the clean-up made
  // invariant; annotate usage on the final code.
  pm.addPass(createDevirtualize());
  pm.addPass(createNarrowScopes());
  pm.addPass(createLoopInvariantCodeMotion());
  pm.addPass(createUnroll());
  pm.addPass(createCanonicalizerPass());
  pm.addPass(createCSEPass());
  pm.addPass(createDevirtualize());
  pm.addPass(createLoopInvariantCodeMotion());
  pm.addPass(createResourceUsage());
}

void luisa::ir::buildFastCompilePipeline(OpPassManager &pm) {
  // Only what the runtime needs: the usage annotations.
  pm.addPass(createResourceUsage());
}

LogicalResult luisa::ir::buildPipeline(OpPassManager &pm, llvm::StringRef name,
                                       llvm::raw_ostream &errors) {
  if (name.empty() || name == "default") {
    buildDefaultPipeline(pm);
    return success();
  }
  if (name == "fast-compile") {
    buildFastCompilePipeline(pm);
    return success();
  }
  if (name == "none") {
    pm.addPass(createResourceUsage());
    return success();
  }
  // A textual pipeline, e.g. "luisa-licm,luisa-unroll{factor=2}"; the usage
  // annotations are always added at the end. Parsing needs the passes in
  // MLIR's registry, which a backend has not filled.
  static std::once_flag registered;
  std::call_once(registered, [] {
    luisa::ir::registerLuisaPasses();
    registerCanonicalizerPass();
    registerCSEPass();
  });
  if (failed(parsePassPipeline(name, pm, errors)))
    return failure();
  pm.addPass(createResourceUsage());
  return success();
}

void luisa::ir::attachTagSets(Operation *kernel, llvm::ArrayRef<TagSet> tagSets) {
  if (tagSets.empty())
    return;
  MLIRContext *context = kernel->getContext();
  Builder b(context);
  llvm::SmallVector<NamedAttribute> entries;
  if (auto existing = kernel->getAttrOfType<DictionaryAttr>("luisa.tag_sets"))
    for (NamedAttribute entry : existing)
      entries.push_back(entry);
  for (const TagSet &set : tagSets) {
    llvm::erase_if(entries, [&](NamedAttribute e) { return e.getName() == set.interface; });
    entries.push_back(b.getNamedAttr(set.interface, b.getDenseI64ArrayAttr(set.tags)));
  }
  kernel->setAttr("luisa.tag_sets", b.getDictionaryAttr(entries));
}

LogicalResult luisa::ir::runShaderPipeline(ModuleOp module, Operation *kernel,
                                           llvm::StringRef name,
                                           llvm::ArrayRef<TagSet> tagSets,
                                           std::string &error) {
  attachTagSets(kernel, tagSets);
  const char *env = std::getenv("LUISA_PIPELINE");
  std::string pipeline = env && *env ? std::string(env) : name.str();
  PassManager pm(module.getContext());
  std::string errors;
  llvm::raw_string_ostream stream(errors);
  if (failed(buildPipeline(pm, pipeline, stream))) {
    error = "unknown pass pipeline '" + pipeline + "': " + errors;
    return failure();
  }
  if (failed(pm.run(module))) {
    error = "the pass pipeline '" + pipeline + "' failed";
    return failure();
  }
  return success();
}

void luisa::ir::registerPipelines() {
  PassPipelineRegistration<>("luisa-default-pipeline",
                             "devirtualize, narrow scopes, LICM, unroll, "
                             "canonicalize, CSE, devirtualize, LICM, resource usage",
                             buildDefaultPipeline);
  PassPipelineRegistration<>("luisa-fast-compile-pipeline",
                             "resource usage only", buildFastCompilePipeline);
}

namespace {
std::mutex counterMutex;
llvm::SmallVector<std::pair<std::string, llvm::SmallVector<luisa::ir::PassCounter>>>
    publishedCounters;
} // namespace

void luisa::ir::publishPassCounters(llvm::StringRef pass,
                                    llvm::ArrayRef<PassCounter> counters) {
  std::lock_guard lock{counterMutex};
  auto entry = llvm::find_if(publishedCounters, [&](const auto &e) { return e.first == pass; });
  if (entry == publishedCounters.end()) {
    publishedCounters.emplace_back(pass.str(), llvm::SmallVector<PassCounter>{});
    entry = std::prev(publishedCounters.end());
  }
  auto &sums = entry->second;
  for (const PassCounter &c : counters) {
    auto it = llvm::find_if(sums, [&](const PassCounter &s) {
      return llvm::StringRef(s.name) == c.name;
    });
    if (it == sums.end())
      sums.push_back(c);
    else
      it->value += c.value;
  }
}

llvm::SmallVector<std::pair<std::string, llvm::SmallVector<luisa::ir::PassCounter>>>
luisa::ir::takePassCounters() {
  std::lock_guard lock{counterMutex};
  return std::exchange(publishedCounters, {});
}
