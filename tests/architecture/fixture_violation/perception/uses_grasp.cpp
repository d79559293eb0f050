// A perception source reaching up into grasp/: the include check must refuse it.
#include "binpick/grasp/gripper.h"
