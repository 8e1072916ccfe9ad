// Must not compile: the study engine knows no HTTP, so scalestudy_study's include roots do not hold
// http/ (ctest layering.the_engine_cannot_include_http).
#include "http/study_server.h"
