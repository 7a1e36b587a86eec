// A Go gRPC client of versor, built in GOPATH mode against Debian's Go packages by
// scripts/consumer/go-stubs.sh, with the stubs protoc made from proto/ (no M flags).
//
// Usage: go run main.go HOST:PORT vectors/lecture.json
//
// It makes real calls and checks each answer against the lecture's values, read from the
// vectors file at run time (versor's own output is never the reference):
//   - Multiply qa*qb and qb*qa (lecture/multiply-*), by the vector's rule (rel) and tol;
//   - Convert quaternion -> matrix of [qa, qb], once with the packed `data` field and once
//     with its bytes twin `data_le`: both answers must hold bit-identical numbers, each in
//     the form it was asked in, and qb's matrix must match lecture/to-matrix-qb (abs, tol);
//   - Normalize of the zero quaternion: INVALID_ARGUMENT with a google.rpc.ErrorInfo whose
//     reason is invalid_quaternion (domain versor), read with status.FromError(err).Details().
//
// One line per check; the exit status is 1 when any check fails.
package main

import (
	"context"
	"encoding/binary"
	"encoding/json"
	"fmt"
	"io/ioutil"
	"math"
	"os"
	"time"

	"google.golang.org/genproto/googleapis/rpc/errdetails"
	"google.golang.org/grpc"
	"google.golang.org/grpc/codes"
	"google.golang.org/grpc/status"

	versorv1 "versor.example/gen/go/versor/v1"
)

type quat struct{ W, X, Y, Z float64 }

type vector struct {
	ID    string `json:"id"`
	Op    string `json:"op"`
	Input struct {
		A *quat `json:"a"`
		B *quat `json:"b"`
		Q *quat `json:"q"`
	} `json:"input"`
	Expected struct {
		Quaternion *quat       `json:"quaternion"`
		Matrix     [][]float64 `json:"matrix"`
	} `json:"expected"`
	Rule string  `json:"rule"`
	Tol  float64 `json:"tol"`
}

var failures int

func report(ok bool, name, format string, args ...interface{}) {
	word := "ok  "
	if !ok {
		word = "FAIL"
		failures++
	}
	fmt.Printf("%s %s: %s\n", word, name, fmt.Sprintf(format, args...))
}

func pb(q *quat) *versorv1.Quaternion {
	return &versorv1.Quaternion{W: q.W, X: q.X, Y: q.Y, Z: q.Z}
}

// maxDiff compares got with exp by a vector's rule: abs (|got - exp| <= tol) or rel
// (|got - exp| <= tol * S, S = max |e| over exp, 1 when that is 0); vectors/README.md.
func within(rule string, tol float64, got, exp []float64) (bool, float64) {
	if len(got) != len(exp) {
		return false, math.Inf(1)
	}
	scale := 1.0
	if rule == "rel" {
		s := 0.0
		for _, e := range exp {
			s = math.Max(s, math.Abs(e))
		}
		if s > 0 {
			scale = s
		}
	} else if rule != "abs" {
		return false, math.NaN()
	}
	worst := 0.0
	for i := range got {
		d := math.Abs(got[i] - exp[i])
		if !(d <= tol*scale) { // NaN fails
			return false, d
		}
		worst = math.Max(worst, d)
	}
	return true, worst
}

func toLE(xs []float64) []byte {
	b := make([]byte, 8*len(xs))
	for i, x := range xs {
		binary.LittleEndian.PutUint64(b[8*i:], math.Float64bits(x))
	}
	return b
}

func fromLE(b []byte) ([]float64, error) {
	if len(b)%8 != 0 {
		return nil, fmt.Errorf("%d bytes is not a multiple of 8", len(b))
	}
	xs := make([]float64, len(b)/8)
	for i := range xs {
		xs[i] = math.Float64frombits(binary.LittleEndian.Uint64(b[8*i:]))
	}
	return xs, nil
}

func main() {
	if len(os.Args) != 3 {
		fmt.Fprintln(os.Stderr, "usage: versor-go-check HOST:PORT path/to/vectors/lecture.json")
		os.Exit(2)
	}
	target, vectorsPath := os.Args[1], os.Args[2]

	raw, err := ioutil.ReadFile(vectorsPath)
	if err != nil {
		fmt.Fprintln(os.Stderr, err)
		os.Exit(2)
	}
	var file struct {
		Tests []vector `json:"tests"`
	}
	if err := json.Unmarshal(raw, &file); err != nil {
		fmt.Fprintln(os.Stderr, vectorsPath+":", err)
		os.Exit(2)
	}
	byID := map[string]vector{}
	for _, t := range file.Tests {
		byID[t.ID] = t
	}
	need := func(id string) vector {
		t, ok := byID[id]
		if !ok {
			fmt.Fprintf(os.Stderr, "%s has no vector %s\n", vectorsPath, id)
			os.Exit(2)
		}
		return t
	}

	ctx, cancel := context.WithTimeout(context.Background(), 30*time.Second)
	defer cancel()
	conn, err := grpc.DialContext(ctx, target, grpc.WithInsecure(), grpc.WithBlock())
	if err != nil {
		fmt.Fprintf(os.Stderr, "dial %s: %v\n", target, err)
		os.Exit(1)
	}
	defer conn.Close()
	client := versorv1.NewVersorServiceClient(conn)

	// Multiply: the lecture's qa = [1, 1, 0, 0], qb = [2, 0, -2 sqrt 3, 0], both orders.
	for _, id := range []string{"lecture/multiply-qa-qb", "lecture/multiply-qb-qa"} {
		t := need(id)
		if t.Op != "multiply" || t.Input.A == nil || t.Input.B == nil || t.Expected.Quaternion == nil {
			report(false, "Multiply "+id, "unexpected vector shape")
			continue
		}
		resp, err := client.Multiply(ctx, &versorv1.MultiplyRequest{A: pb(t.Input.A), B: pb(t.Input.B)})
		if err != nil {
			report(false, "Multiply "+id, "error %v", err)
			continue
		}
		q := resp.GetQuaternion()
		e := t.Expected.Quaternion
		got := []float64{q.GetW(), q.GetX(), q.GetY(), q.GetZ()}
		ok, d := within(t.Rule, t.Tol, got, []float64{e.W, e.X, e.Y, e.Z})
		report(ok, "Multiply "+id, "got %v, want %v (%s tol %g, max diff %g)", got,
			[]float64{e.W, e.X, e.Y, e.Z}, t.Rule, t.Tol, d)
	}

	// Convert quaternion -> matrix of [qa, qb], packed doubles and then the bytes twin.
	qa, qbVec := need("lecture/normalize-qa"), need("lecture/to-matrix-qb")
	in := []float64{qa.Input.Q.W, qa.Input.Q.X, qa.Input.Q.Y, qa.Input.Q.Z,
		qbVec.Input.Q.W, qbVec.Input.Q.X, qbVec.Input.Q.Y, qbVec.Input.Q.Z}
	from, to := versorv1.Representation_REPRESENTATION_QUATERNION, versorv1.Representation_REPRESENTATION_MATRIX
	packed, err := client.Convert(ctx, &versorv1.ConvertRequest{From: from, To: to, Data: in})
	if err != nil {
		report(false, "Convert packed data", "error %v", err)
	} else {
		report(len(packed.GetData()) == 18 && len(packed.GetDataLe()) == 0, "Convert packed data",
			"answered in data: %d doubles, data_le %d bytes", len(packed.GetData()), len(packed.GetDataLe()))
	}
	bytesResp, err := client.Convert(ctx, &versorv1.ConvertRequest{From: from, To: to, DataLe: toLE(in)})
	var fromBytes []float64
	if err != nil {
		report(false, "Convert data_le", "error %v", err)
	} else {
		fromBytes, err = fromLE(bytesResp.GetDataLe())
		report(err == nil && len(fromBytes) == 18 && len(bytesResp.GetData()) == 0, "Convert data_le",
			"answered in data_le: %d bytes (%d doubles), data %d doubles (%v)",
			len(bytesResp.GetDataLe()), len(fromBytes), len(bytesResp.GetData()), err)
	}
	if packed != nil && fromBytes != nil {
		same := len(packed.GetData()) == len(fromBytes)
		for i := 0; same && i < len(fromBytes); i++ {
			same = math.Float64bits(packed.GetData()[i]) == math.Float64bits(fromBytes[i])
		}
		report(same, "Convert data vs data_le", "%d doubles bit-identical: %v", len(fromBytes), same)
		var want []float64
		for _, row := range qbVec.Expected.Matrix {
			want = append(want, row...)
		}
		if len(packed.GetData()) == 18 {
			ok, d := within(qbVec.Rule, qbVec.Tol, packed.GetData()[9:], want)
			report(ok, "Convert qb vs lecture/to-matrix-qb", "got %v, want %v (%s tol %g, max diff %g)",
				packed.GetData()[9:], want, qbVec.Rule, qbVec.Tol, d)
		}
	}

	// Normalize of the zero quaternion: INVALID_ARGUMENT, ErrorInfo reason invalid_quaternion.
	_, err = client.Normalize(ctx, &versorv1.NormalizeRequest{Q: &versorv1.Quaternion{}})
	st, isStatus := status.FromError(err)
	switch {
	case err == nil:
		report(false, "Normalize zero", "no error")
	case !isStatus || st.Code() != codes.InvalidArgument:
		report(false, "Normalize zero", "want InvalidArgument, got %v", err)
	default:
		reason, domain, others := "", "", []string{}
		for _, d := range st.Details() {
			switch d := d.(type) {
			case *errdetails.ErrorInfo:
				reason, domain = d.GetReason(), d.GetDomain()
			case error: // a detail that could not be decoded
				others = append(others, "undecodable: "+d.Error())
			default:
				others = append(others, fmt.Sprintf("%T", d))
			}
		}
		report(reason == "invalid_quaternion" && domain == "versor", "Normalize zero",
			"code %v, ErrorInfo reason %q domain %q, other details %v", st.Code(), reason, domain, others)
	}

	if failures > 0 {
		fmt.Printf("%d check(s) failed\n", failures)
		os.Exit(1)
	}
	fmt.Println("all checks passed")
}
