// A policy for the pipe benchmark (BM_Policy_ExecPipe/constant): reads each query line and answers
// at once without parsing it, so the benchmark times the pipe and hitf's side of it alone.
#include <iostream>
#include <string>

int main() {
  std::ios::sync_with_stdio(false);
  std::string line;
  if (!std::getline(std::cin, line)) return 1;  // the handshake
  std::cout << R"({"protocol": "hitf-policy", "version": 1, "name": "constant"})" << std::endl;
  while (std::getline(std::cin, line)) std::cout << R"({"location": "A"})" << std::endl;
  return 0;
}
