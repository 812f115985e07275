/* busy_loop.c - the reference image for `megafc_hil --bare`: an endless loop that never
 * sleeps and touches no peripheral, what simavr runs fastest. */
#include <stdint.h>

volatile uint8_t busy_counter;

int main(void)
{
    for (;;) {
        busy_counter++;
    }
}
