// expect: execution/wiring.hpp: No such file
// Route: include the context's wiring (the World, the tracker, the referee).
#include "execution/wiring.hpp"
