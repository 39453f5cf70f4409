namespace vild::algo {
int algorithms_placeholder() { return 0; }
}  // namespace vild::algo
