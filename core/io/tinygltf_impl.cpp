// Copyright meshres developers. MIT licence.
// The one translation unit holding tinygltf's implementation. No file system
// access of its own (we pass callbacks that check sizes), no image decoding
// (we only read geometry), nlohmann::json from nlohmann-json3-dev.

#define TINYGLTF_IMPLEMENTATION
#include "core/io/tinygltf_config.h"
