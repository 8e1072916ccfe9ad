// Must not compile: the store is below the study engine (docs/architecture.md, "Layers the build
// enforces"), so scalestudy_store's include roots do not hold study/. The ctest
// layering.the_store_cannot_include_the_engine builds this and expects the missing header.
#include "study/engine.h"
