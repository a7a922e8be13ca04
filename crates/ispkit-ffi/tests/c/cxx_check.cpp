// The header compiles as C++ (extern "C" linkage, no C-only constructs).
#include "ispkit.h"

int main() {
    static ispkit_controller c;
    ispkit_controller_params p;
    char err[128];
    if (ispkit_controller_params_default(&p) != ISPKIT_OK) {
        return 1;
    }
    return ispkit_controller_init(&c, &p, 1e-3, err, sizeof err) == ISPKIT_OK ? 0 : 1;
}
