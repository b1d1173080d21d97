// Symbol visibility for the kinfuse SDK and for plugin libraries.
//
// The SDK library is built with hidden visibility; everything a host or a plugin needs across a
// shared-library boundary (interfaces, error types, parameter helpers) is marked
// KINFUSE_SDK_EXPORT so that its type information is unique and exceptions and dynamic_cast work
// across libraries. A plugin library exports exactly one symbol, its registry, with
// KINFUSE_PLUGIN_EXPORT (see plugin.hpp).
#pragma once

#if defined(_WIN32)
#define KINFUSE_SDK_EXPORT __declspec(dllexport)
#define KINFUSE_PLUGIN_EXPORT __declspec(dllexport)
#else
#define KINFUSE_SDK_EXPORT __attribute__((visibility("default")))
#define KINFUSE_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif
