// The file names of movie frames written one file per frame: the user's name is data, never a
// printf format. It holds one frame number field, %d or %0Nd (N from 1 to 9: zero-padded to N
// digits), and %% for a percent sign; any other % sequence is refused.
#pragma once

#include <string>

namespace sfft {

class FrameNames {
  public:
    FrameNames() = default;
    // Parses `pattern`, the name `what` stands for ("the image name"). Throws InputError
    // quoting it and the offending sequence when it holds no frame number, two of them, or
    // another % sequence.
    FrameNames(const std::string& pattern, const std::string& what);

    // The name of frame `frame` (movie frames are numbered from 1).
    std::string Name(int frame) const;

  private:
    std::string before_, after_;  // the literal text around the number, %% already resolved
    int width_ = 0;               // zero-padded to this many digits (0: as many as it takes)
};

}  // namespace sfft
