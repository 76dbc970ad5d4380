"""The hand: its Table I model, the digits' bond graphs and the URDF written from them."""
