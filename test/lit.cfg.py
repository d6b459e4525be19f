# -*- Python -*-
# The lit configuration shared by every suite under test/.

import os
import subprocess

import lit.formats
from lit.llvm import llvm_config

config.name = "Luisa"
config.test_format = lit.formats.ShTest(not llvm_config.use_lit_shell)
config.suffixes = [".lir", ".test"]
config.test_source_root = os.path.dirname(__file__)
config.test_exec_root = os.path.join(config.luisa_obj_root, "test")
config.excludes = ["Inputs", "utils", "unit", "CMakeLists.txt", "README.md",
                   "lit.cfg.py", "lit.site.cfg.py"]

# FileCheck, not, count and split-file come from LLVM 19.
llvm_config.with_environment("PATH", config.llvm_tools_dir, append_path=True)
llvm_config.use_default_substitutions()
# mlir-opt (LLVM 19) writes test inputs our own tools refuse to.
config.substitutions.append(("mlir-opt", os.path.join(config.llvm_tools_dir, "mlir-opt")))

llvm_config.add_tool_substitutions(["luisa-opt", "luisa-translate", "luisa-dsl-tests", "luisa-example-gradient", "luisa-example-scale", "luisa-render", "luisa-opencl-build"], [config.luisa_tools_dir])

config.substitutions.append(("%python", config.python_executable))
config.substitutions.append(("%cxx", config.cxx_compiler))
config.substitutions.append(("%dsl_flags", config.dsl_flags))
config.substitutions.append(("%luisa_src_root", config.luisa_src_root))
config.substitutions.append(("%luisa_obj_root", config.luisa_obj_root))
config.substitutions.append(("%utils", os.path.join(config.luisa_src_root, "test", "utils")))

# PoCL's kernel cache goes under the build directory, never into $HOME.
config.environment["POCL_CACHE_DIR"] = os.path.join(config.luisa_obj_root, "pocl-cache")
config.environment["LUISA_CACHE_DIR"] = os.path.join(config.luisa_obj_root, "luisa-cache")
# The `opencl` feature: luisa-opencl-build was built and finds a device that
# builds a trivial kernel. Tests that need it say `REQUIRES: opencl`.
opencl_build = os.path.join(config.luisa_tools_dir, "luisa-opencl-build")
if os.path.exists(opencl_build):
    env = dict(os.environ, POCL_CACHE_DIR=config.environment["POCL_CACHE_DIR"])
    probe = subprocess.run([opencl_build, "-"], input=b"__kernel void k(void) {}",
                           capture_output=True, env=env)
    if probe.returncode == 0:
        config.available_features.add("opencl")
    else:
        lit_config.note("no OpenCL device, the OpenCL build tests are unsupported: " +
                        probe.stderr.decode(errors="replace").strip())
else:
    lit_config.note("luisa-opencl-build was not built (no OpenCL ICD loader): "
                    "the OpenCL build tests are unsupported")
