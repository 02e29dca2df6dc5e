"""The DCT (segment) mode: 16-frame segments, DCT, run-length and Huffman codes of this project's own design."""
