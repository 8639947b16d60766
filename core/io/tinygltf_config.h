// Copyright meshres developers. MIT licence.
#pragma once
// Private to core/io: tinygltf with the same configuration in every TU that
// includes it (the implementation lives in tinygltf_impl.cpp).

#define TINYGLTF_NO_FS
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <fstream> // tinygltf 2.7 uses std::ofstream without including it under TINYGLTF_NO_FS
#include <tiny_gltf.h>
