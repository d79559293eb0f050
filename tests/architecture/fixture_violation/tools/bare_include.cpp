// A tool including a package header without the binpick/ prefix it has once installed: the
// include check must refuse it.
#include "geometry/mesh.h"
