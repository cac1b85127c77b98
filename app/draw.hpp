// Drawings of diagrams: Graphviz DOT text for `blocksim draw` and `run --plot`. Blocks are
// tables with their name and type, inputs on the left and outputs on the right, coloured by
// the role their type declares; connections are edges labelled with the signal and its size;
// feedback edges are reversed for the layout so the forward path runs left to right;
// subsystems are clusters (or single blocks below --depth); logged outputs are marked; the
// blocks and wires of an algebraic loop are red. Every text from the diagram is escaped
// for DOT's HTML-like labels, and node names are numbers, never diagram text.
#pragma once

#include <filesystem>
#include <string>

#include "framework/loader/diagram_loader.hpp"

namespace blocksim {

struct DrawOptions {
  bool flat = false;  // no subsystem clusters: the flattened diagram, hierarchical names
  int depth = -1;     // subsystems nested deeper than this are drawn as one block (-1: none)
};

std::string diagram_dot(const DiagramForDrawing& d, const DrawOptions& options = {});

// Text for an HTML-like DOT label: & < > " ' escaped, control characters as spaces.
std::string dot_html(const std::string& s);

// Writes the drawing: FILE.dot as DOT text; .svg, .png or .pdf through Graphviz's `dot`.
// Throws std::runtime_error (dot missing, unknown extension, write failure).
void write_drawing(const std::string& dot, const std::filesystem::path& out);

}  // namespace blocksim
