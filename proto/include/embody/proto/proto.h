// Everything of embody::proto in one include.
#pragma once

#include "embody/proto/binary.h"
#include "embody/proto/messages.h"
#include "embody/proto/text.h"
#include "embody/proto/token.h"
#include "embody/proto/wire.h"
