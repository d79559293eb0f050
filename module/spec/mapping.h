#pragma once
/// @file
/// The spec-to-code mapping as Markdown, generated from the one field table
/// (internal/fields.h). docs/spec-mapping.md holds this text; a test keeps them equal, and
/// `binpick docs spec-mapping` prints it.

#include <string>

namespace binpick::spec {

/// Markdown tables: one per type with spec name (Japanese), English, C++ member, JSON key, M/O
/// and multiplicity; then the enumerations, the crsId registry and the subsystem ids.
std::string SpecMappingMarkdown();

}  // namespace binpick::spec
