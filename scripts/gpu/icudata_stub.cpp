// A stand-in for ICU's 30 MB data library in the GPU machine's kit (scripts/gpu/make-kit.sh):
// Qt 5 links ICU, but the viewer uses none of ICU's data (Qt's UTF-8 and Latin-1 codecs
// are its own), and the device call carries 64 MiB in all. ICU finds no valid common data
// here and reports an error to any caller that needs it; nothing in lfcvr does.
extern "C" {
__attribute__((visibility("default"))) extern const unsigned char icudt72_dat[64];
const unsigned char icudt72_dat[64] = {0};
}
