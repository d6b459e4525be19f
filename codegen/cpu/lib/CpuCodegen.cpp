//===- CpuCodegen.cpp - luisa modules to optimized LLVM IR ----------------===//
//
// Drives the lowering (luisa-expand-math, convert-luisa-to-llvm), translates
// the LLVM dialect to LLVM IR, adds one entry point per kernel following
// ABI.h and runs LLVM's optimization pipeline.
//
//===----------------------------------------------------------------------===//

#include "luisa/codegen/cpu/CpuCodegen.h"

#include "luisa/codegen/cpu/ABI.h"
#include "luisa/ir/Layout.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/LuisaTypes.h"
#include "luisa/passes/Passes.h"

#include "mlir/Dialect/ControlFlow/IR/ControlFlow.h"
#include "mlir/Dialect/Func/IR/FuncOps.h"
#include "mlir/Dialect/LLVMIR/LLVMDialect.h"
#include "mlir/Dialect/LLVMIR/Transforms/Passes.h"
#include "mlir/IR/Verifier.h"
#include "mlir/Pass/PassManager.h"
#include "mlir/Target/LLVMIR/Dialect/Builtin/BuiltinToLLVMIRTranslation.h"
#include "mlir/Target/LLVMIR/Dialect/LLVMIR/LLVMToLLVMIRTranslation.h"
#include "mlir/Target/LLVMIR/Export.h"
#include "mlir/Tools/mlir-translate/Translation.h"

#include "llvm/ExecutionEngine/Orc/JITTargetMachineBuilder.h"
#include "llvm/IR/IRBuilder.h"
#include "llvm/IR/Module.h"
#include "llvm/IR/Verifier.h"
#include "llvm/Passes/PassBuilder.h"
#include "llvm/Support/CommandLine.h"
#include "llvm/Support/TargetSelect.h"
#include "llvm/Target/TargetMachine.h"

#include <mutex>

using namespace mlir;
using namespace luisa::ir;
using luisa::cpu::ArgumentInfo;
using luisa::cpu::KernelInfo;
namespace abi = luisa::cpu::abi;

namespace {

/// Layout of a resource descriptor in the argument buffer (ABI.h).
std::pair<uint64_t, uint64_t> descriptorLayout(ArgumentInfo::Kind kind) {
  switch (kind) {
  case ArgumentInfo::Kind::Buffer:
    return {sizeof(luisa::cpu::BufferDescriptor),
            alignof(luisa::cpu::BufferDescriptor)};
  case ArgumentInfo::Kind::Image:
  case ArgumentInfo::Kind::Volume:
    return {sizeof(luisa::cpu::ImageDescriptor),
            alignof(luisa::cpu::ImageDescriptor)};
  case ArgumentInfo::Kind::Accel:
    return {sizeof(luisa::cpu::AccelDescriptor),
            alignof(luisa::cpu::AccelDescriptor)};
  default:
    return {sizeof(void *), alignof(void *)};
  }
}

ArgumentInfo::Kind argumentKind(Type type) {
  if (isa<BufferType>(type))
    return ArgumentInfo::Kind::Buffer;
  if (isa<ImageType>(type))
    return ArgumentInfo::Kind::Image;
  if (isa<VolumeType>(type))
    return ArgumentInfo::Kind::Volume;
  if (isa<BindlessType>(type))
    return ArgumentInfo::Kind::Bindless;
  if (isa<AccelType>(type))
    return ArgumentInfo::Kind::Accel;
  return ArgumentInfo::Kind::Value;
}


void initializeNativeTarget() {
  static std::once_flag once;
  std::call_once(once, [] {
    llvm::InitializeNativeTarget();
    llvm::InitializeNativeTargetAsmPrinter();
  });
}

std::unique_ptr<llvm::TargetMachine> createHostTargetMachine() {
  initializeNativeTarget();
  auto builder = llvm::orc::JITTargetMachineBuilder::detectHost();
  if (!builder) {
    llvm::consumeError(builder.takeError());
    return nullptr;
  }
  builder->setCodeGenOptLevel(llvm::CodeGenOptLevel::Aggressive);
  auto machine = builder->createTargetMachine();
  if (!machine) {
    llvm::consumeError(machine.takeError());
    return nullptr;
  }
  return std::move(*machine);
}

/// Emits `for (iv = begin; iv < end; ++iv) body(iv)` (unsigned).
template <typename Body>
void emitLoop(llvm::IRBuilder<> &b, llvm::Value *begin, llvm::Value *end,
              const llvm::Twine &name, Body body) {
  llvm::LLVMContext &context = b.getContext();
  llvm::Function *function = b.GetInsertBlock()->getParent();
  llvm::BasicBlock *preheader = b.GetInsertBlock();
  auto *header = llvm::BasicBlock::Create(context, name + ".header", function);
  auto *loop = llvm::BasicBlock::Create(context, name + ".body", function);
  auto *exit = llvm::BasicBlock::Create(context, name + ".exit", function);
  b.CreateBr(header);
  b.SetInsertPoint(header);
  llvm::PHINode *iv = b.CreatePHI(b.getInt32Ty(), 2, name);
  iv->addIncoming(begin, preheader);
  b.CreateCondBr(b.CreateICmpULT(iv, end), loop, exit);
  b.SetInsertPoint(loop);
  body(iv);
  llvm::Value *next = b.CreateAdd(iv, b.getInt32(1), name + ".next",
                                  /*HasNUW=*/true);
  iv->addIncoming(next, b.GetInsertBlock());
  b.CreateBr(header);
  b.SetInsertPoint(exit);
}

llvm::Value *bytePointer(llvm::IRBuilder<> &b, llvm::Value *base,
                         uint64_t offset) {
  return b.CreateConstInBoundsGEP1_64(b.getInt8Ty(), base, offset);
}

/// Loads the kernel's arguments from the argument buffer, in the register
/// form the thread function takes.
llvm::SmallVector<llvm::Value *> loadArguments(llvm::IRBuilder<> &b,
                                               llvm::Function *thread,
                                               const KernelInfo &info,
                                               llvm::Value *buffer) {
  llvm::SmallVector<llvm::Value *> args;
  for (auto [i, arg] : llvm::enumerate(info.arguments)) {
    llvm::Value *address = bytePointer(b, buffer, arg.offset);
    if (arg.kind != ArgumentInfo::Kind::Value) {
      args.push_back(address);
      continue;
    }
    llvm::Type *type = thread->getArg(i)->getType();
    if (type->isIntOrIntVectorTy(1)) {
      // Bools are bytes in memory.
      llvm::Type *memory = type->getWithNewBitWidth(8);
      llvm::Value *bytes =
          b.CreateAlignedLoad(memory, address, llvm::Align(arg.alignment));
      args.push_back(b.CreateICmpNE(bytes, llvm::Constant::getNullValue(memory)));
    } else {
      args.push_back(
          b.CreateAlignedLoad(type, address, llvm::Align(arg.alignment)));
    }
  }
  return args;
}

/// A field of a ThreadContext or LaunchConfig, as a vector<3xi32>.
llvm::Value *loadUInt3(llvm::IRBuilder<> &b, llvm::Value *base, size_t offset) {
  auto *type = llvm::FixedVectorType::get(b.getInt32Ty(), 3);
  return b.CreateAlignedLoad(type, bytePointer(b, base, offset),
                             llvm::Align(16));
}
void storeUInt3(llvm::IRBuilder<> &b, llvm::Value *value, llvm::Value *base,
                size_t offset) {
  b.CreateAlignedStore(value, bytePointer(b, base, offset), llvm::Align(16));
}

/// ThreadEntry: loads the arguments and runs one thread.
void emitThreadEntry(llvm::Module &module, llvm::Function *thread,
                     const KernelInfo &info) {
  llvm::LLVMContext &context = module.getContext();
  auto *ptr = llvm::PointerType::getUnqual(context);
  auto *type = llvm::FunctionType::get(llvm::Type::getVoidTy(context),
                                       {ptr, ptr}, false);
  auto *entry = llvm::Function::Create(type, llvm::Function::ExternalLinkage,
                                       info.entrySymbol, module);
  llvm::IRBuilder<> b(llvm::BasicBlock::Create(context, "entry", entry));
  llvm::SmallVector<llvm::Value *> args =
      loadArguments(b, thread, info, entry->getArg(0));
  args.push_back(entry->getArg(1));
  b.CreateCall(thread, args);
  b.CreateRetVoid();
}

/// BlockRangeEntry: runs every thread of blocks [begin, end) in order, with
/// the thread function inlined into the innermost loop.
void emitBlockRangeEntry(llvm::Module &module, llvm::Function *thread,
                         const KernelInfo &info) {
  llvm::LLVMContext &context = module.getContext();
  auto *ptr = llvm::PointerType::getUnqual(context);
  auto *i32 = llvm::Type::getInt32Ty(context);
  auto *type = llvm::FunctionType::get(llvm::Type::getVoidTy(context),
                                       {ptr, ptr, i32, i32}, false);
  auto *entry = llvm::Function::Create(type, llvm::Function::ExternalLinkage,
                                       info.entrySymbol, module);
  thread->addFnAttr(llvm::Attribute::AlwaysInline);
  // Nothing writes the argument buffer or the launch configuration while a
  // dispatch runs: the descriptors' loads may be hoisted out of the loops.
  for (unsigned i : {0u, 1u}) {
    entry->addParamAttr(i, llvm::Attribute::NoAlias);
    entry->addParamAttr(i, llvm::Attribute::ReadOnly);
  }
  llvm::IRBuilder<> b(llvm::BasicBlock::Create(context, "entry", entry));
  llvm::Value *arguments = entry->getArg(0), *launch = entry->getArg(1);
  llvm::Value *begin = entry->getArg(2), *end = entry->getArg(3);

  llvm::AllocaInst *threadContext = b.CreateAlloca(
      llvm::ArrayType::get(b.getInt8Ty(), abi::kThreadContextSize));
  threadContext->setAlignment(llvm::Align(abi::kThreadContextAlignment));
  if (info.sharedMemorySize > 0) {
    llvm::AllocaInst *shared = b.CreateAlloca(
        llvm::ArrayType::get(b.getInt8Ty(), info.sharedMemorySize));
    shared->setAlignment(llvm::Align(16));
    b.CreateAlignedStore(shared, bytePointer(b, threadContext, abi::kSharedOffset),
                         llvm::Align(alignof(void *)));
  }
  llvm::SmallVector<llvm::Value *> args =
      loadArguments(b, thread, info, arguments);
  args.push_back(threadContext);

  llvm::Value *dispatchSize = loadUInt3(b, launch, abi::kLaunchDispatchSizeOffset);
  llvm::Value *blockSize = loadUInt3(b, launch, abi::kLaunchBlockSizeOffset);
  llvm::Value *gridSize = loadUInt3(b, launch, abi::kLaunchGridSizeOffset);
  storeUInt3(b, dispatchSize, threadContext, abi::kDispatchSizeOffset);
  storeUInt3(b, blockSize, threadContext, abi::kBlockSizeOffset);
  b.CreateAlignedStore(
      b.CreateAlignedLoad(ptr, bytePointer(b, launch, abi::kLaunchDispatchOffset),
                          llvm::Align(alignof(void *))),
      bytePointer(b, threadContext, abi::kDispatchOffset),
      llvm::Align(alignof(void *)));
  llvm::Value *gridX = b.CreateExtractElement(gridSize, uint64_t(0));
  llvm::Value *gridY = b.CreateExtractElement(gridSize, uint64_t(1));

  emitLoop(b, begin, end, "block", [&](llvm::Value *linear) {
    llvm::Value *x = b.CreateURem(linear, gridX);
    llvm::Value *rest = b.CreateUDiv(linear, gridX);
    llvm::Value *y = b.CreateURem(rest, gridY);
    llvm::Value *z = b.CreateUDiv(rest, gridY);
    llvm::Value *blockId = llvm::PoisonValue::get(
        llvm::FixedVectorType::get(b.getInt32Ty(), 3));
    blockId = b.CreateInsertElement(blockId, x, uint64_t(0));
    blockId = b.CreateInsertElement(blockId, y, uint64_t(1));
    blockId = b.CreateInsertElement(blockId, z, uint64_t(2));
    storeUInt3(b, blockId, threadContext, abi::kBlockIdOffset);
    // The last block in a dimension may be partial.
    llvm::Value *origin = b.CreateMul(blockId, blockSize);
    llvm::Value *extent = b.CreateBinaryIntrinsic(
        llvm::Intrinsic::umin, blockSize, b.CreateSub(dispatchSize, origin));
    auto limit = [&](uint64_t i) { return b.CreateExtractElement(extent, i); };
    emitLoop(b, b.getInt32(0), limit(2), "tz", [&](llvm::Value *tz) {
      emitLoop(b, b.getInt32(0), limit(1), "ty", [&](llvm::Value *ty) {
        emitLoop(b, b.getInt32(0), limit(0), "tx", [&](llvm::Value *tx) {
          llvm::Value *threadId = llvm::PoisonValue::get(
              llvm::FixedVectorType::get(b.getInt32Ty(), 3));
          threadId = b.CreateInsertElement(threadId, tx, uint64_t(0));
          threadId = b.CreateInsertElement(threadId, ty, uint64_t(1));
          threadId = b.CreateInsertElement(threadId, tz, uint64_t(2));
          storeUInt3(b, threadId, threadContext, abi::kThreadIdOffset);
          storeUInt3(b, b.CreateAdd(origin, threadId), threadContext,
                     abi::kDispatchIdOffset);
          b.CreateCall(thread, args);
        });
      });
    });
  });
  b.CreateRetVoid();
}

} // namespace

llvm::SmallVector<KernelInfo> luisa::cpu::getKernelInfo(ModuleOp module) {
  llvm::SmallVector<KernelInfo> result;
  llvm::DenseMap<Operation *, bool> barrierMemo;
  for (auto kernel : module.getOps<KernelOp>()) {
    KernelInfo &info = result.emplace_back();
    info.name = kernel.getSymName().str();
    info.dimension = kernel.getDimension();
    for (auto [i, extent] : llvm::enumerate(kernel.getBlockSize()))
      if (i < 3)
        info.blockSize[i] = extent;
    info.usesBarrier = usesBarrier(kernel.getOperation(), module, barrierMemo);
    info.entrySymbol = "luisa_kernel_" + info.name +
                       (info.usesBarrier ? "_thread" : "_blocks");
    uint64_t offset = 0, alignment = 16;
    for (Type type : kernel.getArgumentTypes()) {
      ArgumentInfo &arg = info.arguments.emplace_back();
      arg.kind = argumentKind(type);
      if (arg.kind == ArgumentInfo::Kind::Value) {
        TypeLayout layout = *getTypeLayout(type);
        arg.size = layout.size;
        arg.alignment = layout.alignment;
      } else {
        std::tie(arg.size, arg.alignment) = descriptorLayout(arg.kind);
      }
      if (auto buffer = dyn_cast<BufferType>(type))
        arg.elementStride = getTypeLayout(buffer.getElementType())->size;
      if (auto image = dyn_cast<ImageType>(type))
        arg.pixelKind = unsigned(image.getPixelKind());
      if (auto volume = dyn_cast<VolumeType>(type))
        arg.pixelKind = unsigned(volume.getPixelKind());
      offset = llvm::alignTo(offset, arg.alignment);
      arg.offset = offset;
      offset += arg.size;
      alignment = std::max(alignment, arg.alignment);
    }
    info.argumentBufferAlignment = alignment;
    info.argumentBufferSize = llvm::alignTo(offset, alignment);
    uint64_t shared = 0;
    kernel.walk([&](SharedOp op) {
      TypeLayout layout =
          *getTypeLayout(cast<RefType>(op.getType()).getPointee());
      shared = llvm::alignTo(shared, layout.alignment) + layout.size;
    });
    info.sharedMemorySize = shared;
  }
  return result;
}

std::unique_ptr<llvm::Module>
luisa::cpu::translateToLLVMIR(ModuleOp module, llvm::LLVMContext &llvmContext,
                              const CodegenOptions &options) {
  MLIRContext *context = module.getContext();
  llvm::SmallVector<KernelInfo> kernels = getKernelInfo(module);

  DialectRegistry registry;
  registry.insert<LLVM::LLVMDialect, func::FuncDialect, cf::ControlFlowDialect>();
  registerBuiltinDialectTranslation(registry);
  registerLLVMDialectTranslation(registry);
  context->appendDialectRegistry(registry);

  PassManager pm(context);
  // The intermediate IR mixes dialects no verifier accepts; the LLVM dialect
  // module is verified once at the end.
  pm.enableVerifier(false);
  pm.addPass(createExpandMath());
  pm.addPass(createConvertLuisaToLLVMPass(options.fastMath, options.boundsChecks));
  pm.addPass(LLVM::createDIScopeForLLVMFuncOpPass());
  if (failed(pm.run(module)) || failed(verify(module)))
    return nullptr;

  std::unique_ptr<llvm::Module> llvmModule =
      translateModuleToLLVMIR(module, llvmContext, "luisa");
  if (!llvmModule)
    return nullptr;
  if (std::unique_ptr<llvm::TargetMachine> machine = createHostTargetMachine()) {
    llvmModule->setDataLayout(machine->createDataLayout());
    llvmModule->setTargetTriple(machine->getTargetTriple().str());
  }
  for (const KernelInfo &info : kernels) {
    llvm::Function *thread =
        llvmModule->getFunction("luisa.kernel." + info.name);
    assert(thread && "every kernel has a thread function");
    if (info.usesBarrier)
      emitThreadEntry(*llvmModule, thread, info);
    else
      emitBlockRangeEntry(*llvmModule, thread, info);
  }
  std::string message;
  llvm::raw_string_ostream os(message);
  if (llvm::verifyModule(*llvmModule, &os)) {
    emitError(module.getLoc()) << "the CPU code generator produced invalid "
                                  "LLVM IR (a bug): "
                               << message;
    return nullptr;
  }
  return llvmModule;
}

void luisa::cpu::optimizeModule(llvm::Module &module, unsigned optLevel,
                                llvm::TargetMachine *targetMachine) {
  std::unique_ptr<llvm::TargetMachine> host;
  if (!targetMachine) {
    host = createHostTargetMachine();
    targetMachine = host.get();
  }
  llvm::LoopAnalysisManager lam;
  llvm::FunctionAnalysisManager fam;
  llvm::CGSCCAnalysisManager cgam;
  llvm::ModuleAnalysisManager mam;
  llvm::PipelineTuningOptions tuning;
  tuning.LoopVectorization = optLevel >= 2;
  tuning.SLPVectorization = optLevel >= 2;
  llvm::PassBuilder builder(targetMachine, tuning);
  builder.registerModuleAnalyses(mam);
  builder.registerCGSCCAnalyses(cgam);
  builder.registerFunctionAnalyses(fam);
  builder.registerLoopAnalyses(lam);
  builder.crossRegisterProxies(lam, fam, cgam, mam);
  llvm::OptimizationLevel level = llvm::OptimizationLevel::O0;
  switch (optLevel) {
  case 0:
    break;
  case 1:
    level = llvm::OptimizationLevel::O1;
    break;
  case 2:
    level = llvm::OptimizationLevel::O2;
    break;
  default:
    level = llvm::OptimizationLevel::O3;
    break;
  }
  llvm::ModulePassManager passes =
      optLevel == 0 ? builder.buildO0DefaultPipeline(level)
                    : builder.buildPerModuleDefaultPipeline(level);
  passes.run(module, mam);
}

void luisa::cpu::registerToLLVMIRTranslation() {
  static llvm::cl::opt<unsigned> optLevel(
      "luisa-opt-level",
      llvm::cl::desc("LLVM optimization level of --luisa-to-llvmir (0-3)"),
      llvm::cl::init(0));
  static llvm::cl::opt<bool> fastMath(
      "luisa-fast-math",
      llvm::cl::desc("fast-math code generation for --luisa-to-llvmir"),
      llvm::cl::init(false));
  static llvm::cl::opt<bool> boundsChecks(
      "luisa-bounds-checks",
      llvm::cl::desc("check buffer indices in --luisa-to-llvmir output"),
      llvm::cl::init(false));
  TranslateFromMLIRRegistration registration(
      "luisa-to-llvmir", "translate a luisa module to LLVM IR (CPU backend)",
      [](Operation *op, llvm::raw_ostream &os) -> LogicalResult {
        auto module = dyn_cast<ModuleOp>(op);
        if (!module)
          return op->emitError("expected a builtin.module");
        llvm::LLVMContext llvmContext;
        CodegenOptions options;
        options.fastMath = fastMath;
        options.boundsChecks = boundsChecks;
        options.optLevel = optLevel;
        std::unique_ptr<llvm::Module> llvmModule =
            translateToLLVMIR(module, llvmContext, options);
        if (!llvmModule)
          return failure();
        if (options.optLevel > 0)
          optimizeModule(*llvmModule, options.optLevel, nullptr);
        llvmModule->print(os, nullptr);
        return success();
      },
      [](DialectRegistry &registry) { registerLuisaDialects(registry); });
}
