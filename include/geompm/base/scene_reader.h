#pragma once
// Reads a scene from a deal.II parameter file, applies command-line
// overrides, and validates it before any work is done.

#include <geompm/base/scene.h>

#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace geompm
{
  /// A user error in the input: the message names the file, the entry and
  /// what is expected. main() prints it and exits with status 2.
  class InputError : public std::runtime_error
  {
  public:
    using std::runtime_error::runtime_error;
  };

  /// Read @p file, apply @p overrides ("Section/Sub/Entry=value") and
  /// validate. Throws InputError.
  Scene read_scene(const std::string &             file,
                   const std::vector<std::string> &overrides = {});

  /// Write every parameter with its default and documentation. With a file,
  /// the material and body sections it names are listed; without one, an
  /// example material and body show their entries.
  void print_parameters(std::ostream &                  out,
                        const std::string &             file,
                        const std::vector<std::string> &overrides = {});
} // namespace geompm
