//===- runtime.h - the whole runtime API -------------------------*- C++ -*-===//
#pragma once
#include "luisa/runtime/context.h"
#include "luisa/runtime/device.h"
