#include <gtest/gtest.h>

#include "binpick/module/core/state_machine.h"
#include "tests/support/doc_section.h"

namespace binpick::module {
namespace {

TEST(StateMachineDoc, MatchesTheTransitionTable) {
  EXPECT_EQ(testing::GeneratedSection("docs/state-machine.md", "binpick docs state-machine"),
            StateMachineMarkdown())
      << "docs/state-machine.md is stale: run `binpick docs state-machine` and paste the output "
         "between the markers";
}

TEST(StateMachineDoc, DiagramHasEveryRule) {
  const std::string text = StateMachineMarkdown();
  EXPECT_NE(text.find("Paused --> Working : pause_release [H]"), std::string::npos) << text;
  EXPECT_NE(text.find("NonCollaborative --> Collaborative : collaboration_start"),
            std::string::npos);
  EXPECT_NE(text.find("FaultStopped --> Initializing : recover (ext)"), std::string::npos);
  std::size_t arrows = 0;
  for (std::size_t at = text.find(" --> "); at != std::string::npos;
       at = text.find(" --> ", at + 1)) {
    ++arrows;
  }
  // One arrow per rule, plus three initial-state arrows and the final one.
  EXPECT_EQ(arrows, TransitionTable().size() + 4);
}

}  // namespace
}  // namespace binpick::module
