#include <cstdio>
int main() { std::puts("egotrack"); return 0; }
