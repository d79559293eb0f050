// planning may use grasp, but not grasp's internal headers: the include check must refuse it.
#include "binpick/grasp/internal/detail.h"
