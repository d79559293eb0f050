#include "binpick/module/spec/mapping.h"

#include <gtest/gtest.h>

#include "tests/support/doc_section.h"

namespace binpick::spec {
namespace {

TEST(SpecMappingDoc, MatchesTheFieldTable) {
  // Regenerate with: binpick docs spec-mapping (paste between the markers).
  EXPECT_EQ(testing::GeneratedSection("docs/spec-mapping.md", "binpick docs spec-mapping"),
            SpecMappingMarkdown())
      << "docs/spec-mapping.md is stale: run `binpick docs spec-mapping` and paste the output "
         "between the markers";
}

TEST(SpecMappingDoc, NamesEveryTypeOnce) {
  const std::string text = SpecMappingMarkdown();
  for (const char* heading :
       {"### 3.2.1.11 作業指令 (Work command)", "### 3.2.2.5 周辺環境認識結果",
        "### 3.2.3.2 作業指令応答", "| 15 | `matrix4x4_m` |", "| 2 | `work_detection` |"}) {
    EXPECT_NE(text.find(heading), std::string::npos) << heading;
  }
  EXPECT_NE(text.find("| ピッキング個数 | Pick count | `WorkCommand::pick_count` | `pick_count` | "
                      "natural number | M | 1 |"),
            std::string::npos);
}

}  // namespace
}  // namespace binpick::spec
