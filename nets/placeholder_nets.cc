// (replaced by the nets as they land)
namespace vild::nets {
int nets_placeholder() { return 0; }
}  // namespace vild::nets
