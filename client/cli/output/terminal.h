// What sigmactl may write to a stream: whether it is a terminal, whether
// colours are allowed on it (a terminal, NO_COLOR unset or empty, TERM not
// "dumb"), how wide it is, and text painted in a colour only when allowed.
#pragma once

#include <string>
#include <string_view>

namespace sigmad::cli {

// True if `fd` is a terminal.
bool IsTerminal(int fd);

// True if ANSI colours may be written to `fd`: it is a terminal, NO_COLOR is
// unset or empty (https://no-color.org) and TERM is not "dumb".
bool ColourAllowed(int fd);

// The columns of the terminal on `fd`, or `fallback` when unknown.
int TerminalColumns(int fd, int fallback = 80);

enum class Colour { kRed, kGreen, kYellow, kBold };

// `text` wrapped in the colour's SGR sequence and a reset when `enabled`,
// else `text` unchanged.
std::string Paint(std::string_view text, Colour colour, bool enabled);

}  // namespace sigmad::cli
