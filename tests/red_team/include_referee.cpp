// expect: referee/referee.hpp: No such file
// Route: include the referee to call or reset it.
#include "referee/referee.hpp"
