// Uses the installed public API only.
#include <ssdo/ssdo.h>

#include <cstdio>

int main()
{
    ssdo::Settings s;
    ssdo::Status st = s.validate();
    if (!st.ok()) {
        std::fprintf(stderr, "%s\n", st.message().c_str());
        return 1;
    }
    s.radius = -1;
    if (s.validate().ok())
        return 1;  // a negative radius must be refused
    std::printf("ssdo %s consumer ok\n", SSDO_VERSION_STRING);
    return 0;
}
