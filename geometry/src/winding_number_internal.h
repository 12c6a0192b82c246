#pragma once
#include "dexsynth/geometry/winding_number.h"
