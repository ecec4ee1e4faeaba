// Translation unit of the shared C ABI library: the symbols come from the whole static engine
// archive linked into it; this file only anchors the target.
#include "modeshaper/c_api.h"
