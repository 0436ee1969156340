/* The recorded sequence, included as bytes (SEQUENCE is its path, given with -D). */
    .section .rodata.dz_sequence, "a"
    .balign 4
    .global dz_sequence
    .global dz_sequence_end
dz_sequence:
    .incbin SEQUENCE
dz_sequence_end:
    .section .note.GNU-stack, "", %progbits
