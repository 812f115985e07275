"""Python side of sim_hil: drives the real AVR image inside simavr (build/sim_hil/megafc_hil)."""
