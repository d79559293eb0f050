// planning may use grasp, but not grasp's internal headers: the include check must refuse it.
#include "grasp/internal/detail.h"
