#include "couav/security/pki.hpp"

#include <arpa/inet.h>
#include <openssl/asn1.h>
#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <array>
#include <cstdio>
#include <ctime>
#include <memory>
#include <utility>

namespace couav::security {
namespace {

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Names = std::unique_ptr<GENERAL_NAMES, Deleter<GENERAL_NAMES, GENERAL_NAMES_free>>;

// The operation and OpenSSL's queued reasons (the queue is emptied).
[[noreturn]] void fail(std::string_view what) {
  std::string message = "security: " + std::string(what);
  unsigned long code = 0;
  while ((code = ERR_get_error()) != 0) {
    std::array<char, 256> text{};
    ERR_error_string_n(code, text.data(), text.size());
    message += ": ";
    message += text.data();
  }
  throw SecurityError(message);
}

void check(bool ok, std::string_view what) {
  if (!ok) fail(what);
}

Bio memory_of(std::string_view text) {
  Bio bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  check(bio != nullptr, "a memory buffer");
  return bio;
}

Bio empty_memory() {
  Bio bio(BIO_new(BIO_s_mem()));
  check(bio != nullptr, "a memory buffer");
  return bio;
}

std::string text_of(BIO* bio) {
  char* data = nullptr;
  const long size = BIO_get_mem_data(bio, &data);
  return {data, static_cast<std::size_t>(size)};
}

Key read_key(std::string_view pem) {
  const Bio bio = memory_of(pem);
  Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
  check(key != nullptr, "reading a private key");
  return key;
}

Cert read_cert(std::string_view pem) {
  const Bio bio = memory_of(pem);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  check(cert != nullptr, "reading a certificate");
  return cert;
}

std::string pem_of(X509* cert) {
  const Bio bio = empty_memory();
  check(PEM_write_bio_X509(bio.get(), cert) == 1, "writing a certificate");
  return text_of(bio.get());
}

void add_extension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  check(ext != nullptr, "a certificate extension");
  const int added = X509_add_ext(cert, ext, -1);
  X509_EXTENSION_free(ext);
  check(added == 1, "adding a certificate extension");
}

// A certificate of `subject_key` named CN=common_name, valid `days` days, random 128-bit serial.
Cert new_certificate(EVP_PKEY* subject_key, std::string_view common_name, int days) {
  Cert cert(X509_new());
  check(cert != nullptr, "a certificate");
  check(X509_set_version(cert.get(), 2) == 1, "the certificate version");
  std::unique_ptr<BIGNUM, Deleter<BIGNUM, BN_free>> serial(BN_new());
  check(serial != nullptr && BN_rand(serial.get(), 127, BN_RAND_TOP_ANY, BN_RAND_BOTTOM_ANY) == 1,
        "a random serial number");
  check(BN_to_ASN1_INTEGER(serial.get(), X509_get_serialNumber(cert.get())) != nullptr,
        "the serial number");
  check(X509_gmtime_adj(X509_getm_notBefore(cert.get()), 0) != nullptr &&
            X509_gmtime_adj(X509_getm_notAfter(cert.get()), 60L * 60 * 24 * days) != nullptr,
        "the validity");
  X509_NAME* name = X509_get_subject_name(cert.get());
  const std::string cn(common_name);
  check(X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8,
                                   reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1,
                                   0) == 1,
        "the subject name");
  check(X509_set_pubkey(cert.get(), subject_key) == 1, "the public key");
  return cert;
}

void sign(X509* cert, EVP_PKEY* key) {
  check(X509_sign(cert, key, EVP_sha256()) > 0, "signing a certificate");
}

std::string alternative_names_text(const CertificateSubject& subject) {
  std::string text;
  for (const auto& dns : subject.dns_names) text += (text.empty() ? "" : ",") + ("DNS:" + dns);
  for (const auto& ip : subject.ip_addresses) text += (text.empty() ? "" : ",") + ("IP:" + ip);
  return text;
}

std::string time_text(const ASN1_TIME* time) {
  std::tm tm{};
  check(ASN1_TIME_to_tm(time, &tm) == 1, "reading a validity time");
  std::array<char, 32> text{};
  std::strftime(text.data(), text.size(), "%Y-%m-%dT%H:%M:%S", &tm);
  return text.data();
}

}  // namespace

std::string generate_private_key() {
  Key key(EVP_EC_gen("P-256"));
  check(key != nullptr, "generating a P-256 key");
  const Bio bio = empty_memory();
  check(PEM_write_bio_PrivateKey(bio.get(), key.get(), nullptr, nullptr, 0, nullptr, nullptr) == 1,
        "writing a private key");
  return text_of(bio.get());
}

std::string self_signed_ca(std::string_view key_pem, std::string_view common_name, int days) {
  const Key key = read_key(key_pem);
  Cert cert = new_certificate(key.get(), common_name, days);
  check(X509_set_issuer_name(cert.get(), X509_get_subject_name(cert.get())) == 1, "the issuer");
  add_extension(cert.get(), cert.get(), NID_basic_constraints, "critical,CA:TRUE");
  // digitalSignature: the permissions CA signs the governance and permissions documents
  // itself (S/MIME signer), as Fast DDS expects.
  add_extension(cert.get(), cert.get(), NID_key_usage,
                "critical,digitalSignature,keyCertSign,cRLSign");
  add_extension(cert.get(), cert.get(), NID_subject_key_identifier, "hash");
  sign(cert.get(), key.get());
  return pem_of(cert.get());
}

std::string issue_certificate(std::string_view ca_cert_pem, std::string_view ca_key_pem,
                              std::string_view subject_key_pem, const CertificateSubject& subject,
                              int days) {
  const Cert ca = read_cert(ca_cert_pem);
  const Key ca_key = read_key(ca_key_pem);
  const Key subject_key = read_key(subject_key_pem);
  Cert cert = new_certificate(subject_key.get(), subject.common_name, days);
  check(X509_set_issuer_name(cert.get(), X509_get_subject_name(ca.get())) == 1, "the issuer");
  add_extension(cert.get(), ca.get(), NID_basic_constraints, "critical,CA:FALSE");
  add_extension(cert.get(), ca.get(), NID_key_usage, "critical,digitalSignature,keyAgreement");
  add_extension(cert.get(), ca.get(), NID_ext_key_usage, "serverAuth,clientAuth");
  add_extension(cert.get(), ca.get(), NID_authority_key_identifier, "keyid:always");
  const std::string names = alternative_names_text(subject);
  if (!names.empty()) add_extension(cert.get(), ca.get(), NID_subject_alt_name, names.c_str());
  sign(cert.get(), ca_key.get());
  return pem_of(cert.get());
}

std::string smime_sign(std::string_view document, std::string_view signer_cert_pem,
                       std::string_view signer_key_pem) {
  const Cert signer = read_cert(signer_cert_pem);
  const Key key = read_key(signer_key_pem);
  const int flags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  Bio in = memory_of(document);
  Pkcs7 p7(PKCS7_sign(signer.get(), key.get(), nullptr, in.get(), flags));
  check(p7 != nullptr, "signing a document");
  in = memory_of(document);  // SMIME_write_PKCS7 streams the content again
  const Bio out = empty_memory();
  check(SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags) == 1, "writing S/MIME");
  return text_of(out.get());
}

std::string smime_verify(std::string_view smime, std::string_view ca_cert_pem) {
  const Bio in = memory_of(smime);
  BIO* content = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content));
  const Bio content_owner(content);
  check(p7 != nullptr, "reading S/MIME");
  Store store(X509_STORE_new());
  const Cert ca = read_cert(ca_cert_pem);
  check(store != nullptr && X509_STORE_add_cert(store.get(), ca.get()) == 1, "a trust store");
  const Bio out = empty_memory();
  check(PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) == 1,
        "verifying an S/MIME signature");
  return text_of(out.get());
}

bool certificate_verifies(std::string_view cert_pem, std::string_view ca_cert_pem,
                          std::string_view key_pem) {
  const Cert cert = read_cert(cert_pem);
  const Cert ca = read_cert(ca_cert_pem);
  Store store(X509_STORE_new());
  StoreCtx ctx(X509_STORE_CTX_new());
  check(store != nullptr && ctx != nullptr && X509_STORE_add_cert(store.get(), ca.get()) == 1 &&
            X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) == 1,
        "a trust store");
  const bool chain = X509_verify_cert(ctx.get()) == 1;
  ERR_clear_error();
  if (!chain || key_pem.empty()) return chain;
  const Key key = read_key(key_pem);
  const bool matches = X509_check_private_key(cert.get(), key.get()) == 1;
  ERR_clear_error();
  return matches;
}

std::string subject_of(std::string_view cert_pem) {
  const Cert cert = read_cert(cert_pem);
  const Bio out = empty_memory();
  check(X509_NAME_print_ex(out.get(), X509_get_subject_name(cert.get()), 0, XN_FLAG_RFC2253) >= 0,
        "printing a subject");
  return text_of(out.get());
}

std::vector<std::string> alternative_names_of(std::string_view cert_pem) {
  const Cert cert = read_cert(cert_pem);
  Names names(static_cast<GENERAL_NAMES*>(
      X509_get_ext_d2i(cert.get(), NID_subject_alt_name, nullptr, nullptr)));
  std::vector<std::string> out;
  for (int i = 0; names != nullptr && i < sk_GENERAL_NAME_num(names.get()); ++i) {
    const GENERAL_NAME* name = sk_GENERAL_NAME_value(names.get(), i);
    if (name->type == GEN_DNS) {
      const auto* s = name->d.dNSName;
      out.emplace_back(reinterpret_cast<const char*>(ASN1_STRING_get0_data(s)),
                       static_cast<std::size_t>(ASN1_STRING_length(s)));
    } else if (name->type == GEN_IPADD && ASN1_STRING_length(name->d.iPAddress) == 4) {
      std::array<char, INET_ADDRSTRLEN> text{};
      inet_ntop(AF_INET, ASN1_STRING_get0_data(name->d.iPAddress), text.data(), text.size());
      out.emplace_back(text.data());
    }
  }
  return out;
}

std::pair<std::string, std::string> validity_of(std::string_view cert_pem) {
  const Cert cert = read_cert(cert_pem);
  return {time_text(X509_get0_notBefore(cert.get())), time_text(X509_get0_notAfter(cert.get()))};
}

}  // namespace couav::security
