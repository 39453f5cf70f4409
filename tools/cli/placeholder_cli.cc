namespace vild::cli {
int cli_placeholder() { return 0; }
}  // namespace vild::cli
