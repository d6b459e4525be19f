//===- Passes.h - luisa dialect passes --------------------------*- C++ -*-===//
//
// Declarations of the passes over the luisa dialect (see Passes.td and
// docs/passes.md) and of the pattern sets they are built from.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_PASSES_PASSES_H
#define LUISA_PASSES_PASSES_H

#include "luisa/ir/LuisaAttributes.h"

#include "mlir/IR/BuiltinOps.h"
#include "mlir/Interfaces/FunctionInterfaces.h"
#include "mlir/Pass/Pass.h"

#include <optional>
#include <string>
#include <vector>

namespace mlir {
class OpPassManager;
class RewritePatternSet;
} // namespace mlir

namespace luisa::ir {

#define GEN_PASS_DECL
#include "luisa/passes/Passes.h.inc"

/// The rewrites of the luisa-expand-math pass, for code generators that run
/// them inside their own conversion.
void populateExpandMathPatterns(mlir::RewritePatternSet &patterns);

/// How argument `index` of a kernel or callable uses its resource, as the
/// luisa-resource-usage pass annotated it (std::nullopt when it did not run
/// or the argument is not a resource).
std::optional<Usage> getArgumentUsage(mlir::FunctionOpInterface function,
                                      unsigned index);

/// Runs the analysis of luisa-resource-usage and annotates `module`.
void annotateResourceUsage(mlir::ModuleOp module);

/// What a luisa pass changed: named counters each pass publishes at the end
/// of every run. Debian's LLVM is built without statistics, so MLIR's
/// Pass::Statistic counts nothing; luisa-opt prints these for
/// -mlir-pass-statistics instead.
struct PassCounter {
  const char *name;
  const char *description;
  uint64_t value;
};
void publishPassCounters(llvm::StringRef pass, llvm::ArrayRef<PassCounter> counters);
/// The counters published since the last call, summed per pass, in the
/// order the passes first published.
llvm::SmallVector<std::pair<std::string, llvm::SmallVector<PassCounter>>>
takePassCounters();

/// What luisa-lower-ray-queries does, with the traversal library given as
/// a module (in the same context). On failure `error` says why.
mlir::LogicalResult lowerRayQueries(mlir::ModuleOp module, mlir::ModuleOp library,
                                    std::string &error);

/// What luisa-lower-bindless does, with the heap library given as a module
/// (in the same context); `addresses` as its option. On failure `error`
/// says why.
mlir::LogicalResult lowerBindless(mlir::ModuleOp module, mlir::ModuleOp library,
                                  std::string &error, bool addresses = false);

/// The named pipelines (docs/passes.md).
void buildDefaultPipeline(mlir::OpPassManager &pm);
void buildFastCompilePipeline(mlir::OpPassManager &pm);
/// "default", "fast-compile", "none" (usage annotations only) or a textual
/// pass pipeline (to which the usage annotations are appended).
mlir::LogicalResult buildPipeline(mlir::OpPassManager &pm, llvm::StringRef name,
                                  llvm::raw_ostream &errors);
/// The tags a kernel's dispatches over `interface` can take (known to the
/// host, e.g. the materials a scene uses): what luisa-devirtualize prunes
/// by, as the kernel attribute `luisa.tag_sets`.
struct TagSet {
  std::string interface;
  std::vector<int64_t> tags;
};
void attachTagSets(mlir::Operation *kernel, llvm::ArrayRef<TagSet> tagSets);

/// What a backend runs on a shader's module before code generation:
/// attaches `tagSets` to `kernel`, then runs the pipeline `name` — or the one
/// the environment variable LUISA_PIPELINE names, when set. On failure
/// `error` says why (the pass diagnostics go to the context's handler).
mlir::LogicalResult runShaderPipeline(mlir::ModuleOp module, mlir::Operation *kernel,
                                      llvm::StringRef name,
                                      llvm::ArrayRef<TagSet> tagSets, std::string &error);

/// Registers --luisa-default-pipeline and --luisa-fast-compile-pipeline.
void registerPipelines();

#define GEN_PASS_REGISTRATION
#include "luisa/passes/Passes.h.inc"

} // namespace luisa::ir

#endif // LUISA_PASSES_PASSES_H
