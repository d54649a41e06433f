// A session.update request frame of the common shape read straight from its
// text, without the DOM the dispatcher builds of every other frame: the
// serving path's most frequent request then builds no DOM of the frame and
// no JSON path strings while reading it.
//
// The common shape is what clients send: one request object (not a batch,
// not a notification) with "jsonrpc": "2.0", an id that is null, a string
// or an integer of at most 18 digits, "method": "session.update" and params
// {"session", "poses"?, "factors"?}, their poses {"key", "guess"?, "gt"?,
// "t"?}
// and factors {"type", "keys", "z", "sigmas"?, "beacon"?}, members in any
// order. Anything else (an escape or a non-ASCII byte in a string, a
// duplicate or unknown member, "features", a number the plain reading does
// not cover, any value the strict reader would refuse) makes the reader
// decline, and the frame then takes the strict path, which answers it as
// it always has. A frame it accepts is one the strict path would read to
// the same id and the same SessionUpdateParams, bit for bit.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "sigmad/proto/messages.h"

namespace sigmad {

// The nesting the common shape reaches (frame, params, factors, a factor,
// its z): with a smaller --max-depth the reader declines.
inline constexpr int kUpdateFrameDepth = 5;

struct UpdateFrame {
  nlohmann::json id;  // as the DOM parser reads it: null, string or unsigned
  SessionUpdateParams params;
};

// nullopt: not of the common shape (the frame takes the strict path).
std::optional<UpdateFrame> ReadUpdateFrame(std::string_view frame,
                                           int max_depth);

}  // namespace sigmad
