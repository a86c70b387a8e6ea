#pragma once
/// @file egotrack.hpp
/// Everything of egotrack in one include.

#include "egotrack/config.hpp"
#include "egotrack/ego_motion.hpp"
#include "egotrack/error.hpp"
#include "egotrack/types.hpp"
