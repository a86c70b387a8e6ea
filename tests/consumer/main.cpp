// A consumer of the installed egotrack package: links and runs.
#include <egotrack/egotrack.hpp>

#include <iostream>

int main() {
  egotrack::TrackerConfig config;
  egotrack::validate(config);
  const auto w = egotrack::Warp::identity(egotrack::WarpModelKind::Affine);
  const auto p = w.map({3.0, 4.0});
  std::cout << "egotrack consumer: identity maps (3,4) to (" << p.x << "," << p.y << ")\n";
  return (p.x == 3.0 && p.y == 4.0) ? 0 : 1;
}
