// A random walk on 0..N absorbed at both ends.
dtmc

const int N = 4;

module walk
    x : [0..N] init 1;
    [] x > 0 & x < N -> 0.5 : (x' = x - 1) + 0.5 : (x' = x + 1);
    [] x = 0 | x = N -> (x' = x);
endmodule

label "left" = x = 0;
label "right" = x = N;
label "inside" = x > 0 & x < N;
