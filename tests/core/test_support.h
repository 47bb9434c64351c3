// Moved: the test-support library lives in tests/support/.
#pragma once
#include "tests/support/test_support.h"
